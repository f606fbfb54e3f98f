# Runs EXE sampled OUT and requires OUT to be byte-identical to REF.
execute_process(COMMAND ${EXE} sampled ${OUT} RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${EXE} failed (${rc})")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${OUT} ${REF} RESULT_VARIABLE diff)
if(NOT diff EQUAL 0)
  message(FATAL_ERROR "the core's trajectories differ from ${REF} (diff ${OUT} ${REF})")
endif()
