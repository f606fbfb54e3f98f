include(Catch)
add_executable(ftstune_tests
  main.cpp
  test_so3.cpp
  test_laws.cpp
  test_identities.cpp
  test_rollout.cpp
  test_problem.cpp
  test_cvode.cpp
  test_tuning.cpp
  test_verify.cpp
  test_noise_floor.cpp
  test_architecture.cpp
  test_vehicle.cpp
  test_requirements.cpp
  test_campaign.cpp
  test_certify_interval.cpp
  test_certify_bnb.cpp
  test_certify_attitude.cpp
  test_certify_problem.cpp
  test_pow.cpp
  test_summary_oracle.cpp
  test_paper_oracle.cpp
  test_reference.cpp
  test_controller.cpp)
target_link_libraries(ftstune_tests PRIVATE ftstune_embed ftstune::app ftstune::certify ftstune::tuning ftstune::verify ftstune::core Catch2::Catch2
                                            Ceres::ceres quadmath)
target_compile_definitions(ftstune_tests PRIVATE FTSTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                 FTSTUNE_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}")
# --warn NoTests: a ctest entry whose name matches no test case fails (a name with ";" or
# other characters CMake splits would otherwise run nothing and pass)
catch_discover_tests(ftstune_tests EXTRA_ARGS --warn NoTests)

add_test(NAME cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:ftstune> ${PROJECT_SOURCE_DIR})
# hostile input, round two (issue 28): one test per group of items
foreach(c outputs loader campaign interrupts nonfinite minor)
  add_test(NAME hostile_${c} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/hostile_test.sh ${c} $<TARGET_FILE:ftstune>
    ${PROJECT_SOURCE_DIR})
endforeach()
# certify --check against every field of a certificate changed in turn, and malformed files
# (Debian's python3 or any other: the script needs only the standard library)
find_program(FTSTUNE_PYTHON3 NAMES python3 REQUIRED)
add_test(NAME certify_tamper COMMAND ${FTSTUNE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/certify_tamper.py
  $<TARGET_FILE:ftstune> ${PROJECT_SOURCE_DIR})

# The fuzz harness over the kept corpus and the problems/ files (a crash found by the fuzzer
# is added to tests/fuzz/corpus and stays a test here).
add_executable(fuzz_regression fuzz/fuzz_regression.cpp fuzz/problem_fuzz.cpp)
target_link_libraries(fuzz_regression PRIVATE ftstune::app)
# fuzz/deep: inputs nested 30 000 to 50 000 deep (kept out of the fuzzer's corpus: they would set its
# input length)
add_test(NAME fuzz_regression COMMAND fuzz_regression ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus ${PROJECT_SOURCE_DIR}/problems
  ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/deep)

# ftstune campaign end to end: a reference run, then byte identity for 2 threads,
# shards merged, kill/SIGINT + resume and (when the build has MPI) mpirun -np 2 and 3; the
# MPI cases exit 77 (skipped) when mpirun is absent.
set(CAMPAIGN_WORK ${CMAKE_CURRENT_BINARY_DIR}/campaign_work)
set(CAMPAIGN_MPIRUN mpirun)
if(FTSTUNE_WITH_MPI AND MPIEXEC_EXECUTABLE)
  set(CAMPAIGN_MPIRUN ${MPIEXEC_EXECUTABLE})
endif()
set(campaign_cases threads2 no_simd shards resume_kill resume_sigint checks figures)
if(FTSTUNE_WITH_MPI)
  list(APPEND campaign_cases mpi_np2 mpi_np3 mpi_rank_exit mpi_rank_kill mpi_rank_hang)
endif()
foreach(c ref ${campaign_cases})
  add_test(NAME campaign_${c} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/campaign_test.sh ${c} $<TARGET_FILE:ftstune>
                                      ${PROJECT_SOURCE_DIR} ${CAMPAIGN_WORK} ${CAMPAIGN_MPIRUN})
  set_tests_properties(campaign_${c} PROPERTIES TIMEOUT 180 SKIP_RETURN_CODE 77)
  if(c STREQUAL ref)
    set_tests_properties(campaign_ref PROPERTIES FIXTURES_SETUP campaign_reference)
  else()
    set_tests_properties(campaign_${c} PROPERTIES FIXTURES_REQUIRED campaign_reference)
  endif()
endforeach()
if(FTSTUNE_WITH_MPI)
  # mpirun refuses to run as root without these: for the MPI cases only
  set_tests_properties(campaign_mpi_np2 campaign_mpi_np3 campaign_mpi_rank_exit campaign_mpi_rank_kill campaign_mpi_rank_hang PROPERTIES
    ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1" LABELS mpi)
endif()

# falsify, tolerance and certify on the shared executor (exec/): 1 thread against 2 threads
# and against mpirun -np 2, stdout and output files byte for byte (certify: but for timing).
set(parallel_cases falsify_threads tolerance_threads certify_threads)
if(FTSTUNE_WITH_MPI)
  list(APPEND parallel_cases falsify_mpi tolerance_mpi tolerance_lost certify_mpi)
endif()
foreach(c ${parallel_cases})
  add_test(NAME parallel_${c} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/parallel_test.sh ${c} $<TARGET_FILE:ftstune>
                                      ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/parallel_work ${CAMPAIGN_MPIRUN})
  set_tests_properties(parallel_${c} PROPERTIES TIMEOUT 180 SKIP_RETURN_CODE 77)
  if(c MATCHES "_(mpi|lost)$")
    set_tests_properties(parallel_${c} PROPERTIES
      ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1" LABELS mpi)
  endif()
endforeach()

# The batch rollout against the scalar one (every kernel this CPU runs).
add_executable(ftstune_batch_tests main.cpp test_batch.cpp test_batch_features.cpp test_lane_math.cpp)
target_link_libraries(ftstune_batch_tests PRIVATE ftstune::batch Catch2::Catch2)
target_compile_definitions(ftstune_batch_tests PRIVATE FTSTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
catch_discover_tests(ftstune_batch_tests EXTRA_ARGS --warn NoTests)

# The core's double trajectories against the stored baseline (tests/baseline/trajectories.txt:
# every 50th row and the last of 24 cases, as hex floats): must be identical. A change detector,
# not an oracle: tests/baseline/README.md says what it proves and where correctness is checked
# (tests/paper_oracle.hpp, the identity tests, CVODE).
add_executable(dump_trajectories baseline/dump_trajectories.cpp)
target_link_libraries(dump_trajectories PRIVATE ftstune::core)
add_test(NAME core_trajectories_unchanged
  COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:dump_trajectories> -DOUT=${CMAKE_CURRENT_BINARY_DIR}/trajectories_now.txt
          -DREF=${CMAKE_CURRENT_SOURCE_DIR}/baseline/trajectories.txt -P ${CMAKE_CURRENT_SOURCE_DIR}/baseline/compare.cmake)

# The layers' include rules (docs/extending.md's table, read by scripts/check_layers.py), and
# the checker itself against a tree that breaks them (an upward include from src/ to tests/).
add_test(NAME include_layers COMMAND ${FTSTUNE_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/check_layers.py ${PROJECT_SOURCE_DIR})
add_test(NAME include_layers_catches_a_breach
  COMMAND ${FTSTUNE_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/check_layers.py --rules ${PROJECT_SOURCE_DIR}/docs/extending.md
          ${CMAKE_CURRENT_SOURCE_DIR}/layers_breach)
set_tests_properties(include_layers_catches_a_breach PROPERTIES
  PASS_REGULAR_EXPRESSION "src/breach.hpp:2: includes tests/, but src/ may include only src/")

# The controller as a library (embed/, issue 26): replaying simulate's trajectories through the
# C ABI and the C++ API of libftstune.so, bit for bit.
add_executable(replay_c embed/replay.c)
target_link_libraries(replay_c PRIVATE ftstune::ftstune)
add_executable(replay_cpp embed/replay.cpp)
target_link_libraries(replay_cpp PRIVATE ftstune::ftstune)
add_test(NAME embed_replay COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/embed_replay_test.sh $<TARGET_FILE:ftstune>
  $<TARGET_FILE:replay_c> $<TARGET_FILE:replay_cpp> ${PROJECT_SOURCE_DIR})

# cmake --install into a scratch prefix; the executable, the Python module and both embedding
# examples (find_package and pkg-config) from there in a clean environment (issue 26)
add_test(NAME install COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR}
  $<IF:$<BOOL:${FTSTUNE_PYTHON}>,ON,OFF> ${Python3_EXECUTABLE})
set_tests_properties(install PROPERTIES LABELS install TIMEOUT 300)
