# The Python module ftstune (build/python/ftstune*.so + ftstune.pyi): a thin pybind11 layer
# over ftstune::app (the commands' results), ftstune::tuning, ftstune::verify, ftstune::core.
pybind11_add_module(ftstune_python MODULE ftstune_module.cpp expose_problem.cpp expose_simulate.cpp expose_study.cpp
  expose_tune.cpp expose_campaign.cpp expose_controller.cpp arrays.cpp)
target_include_directories(ftstune_python PRIVATE ${PROJECT_SOURCE_DIR})
set_target_properties(ftstune_python PROPERTIES OUTPUT_NAME ftstune LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(ftstune_python PRIVATE ftstune_embed ftstune::app)
configure_file(ftstune.pyi ${CMAKE_BINARY_DIR}/python/ftstune.pyi COPYONLY)

# cmake --install (cmake/Install.cmake): P/lib/python3/dist-packages, Debian's layout
set(FTSTUNE_INSTALL_PYTHONDIR lib/python3/dist-packages CACHE STRING "Where cmake --install puts the Python module (relative to the prefix)")

if(FTSTUNE_BUILD_TESTS)
  # pytest with the interpreter the module was built for (not the first python3 on PATH)
  add_test(NAME python COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python PROPERTIES ENVIRONMENT
    "PYTHONPATH=${CMAKE_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1;FTSTUNE_EXE=$<TARGET_FILE:ftstune>;FTSTUNE_SOURCE_DIR=${PROJECT_SOURCE_DIR};MPLBACKEND=Agg"
    TIMEOUT 300)
  # the NumPy implementation of the same closed loop (bench/python_baseline.py, the speed
  # comparison's baseline) agrees with ftstune.simulate and simulate_batch to 1e-9 (0.5 s horizon)
  add_test(NAME python_numpy_baseline
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/bench/python_baseline.py --tf 0.5 --check-only)
  set_tests_properties(python_numpy_baseline PROPERTIES LABELS python SKIP_RETURN_CODE 77 TIMEOUT 120
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1")
endif()
