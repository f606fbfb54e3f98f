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
  test_architecture.cpp
  test_vehicle.cpp
  test_certify_interval.cpp
  test_certify_bnb.cpp
  test_certify_attitude.cpp
  test_certify_problem.cpp)
target_link_libraries(ftstune_tests PRIVATE ftstune::app ftstune::certify ftstune::tuning ftstune::verify ftstune::core Catch2::Catch2
                                            Ceres::ceres)
target_compile_definitions(ftstune_tests PRIVATE FTSTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
catch_discover_tests(ftstune_tests)

add_test(NAME cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:ftstune> ${PROJECT_SOURCE_DIR})

# The fuzz harness over the kept corpus and the problems/ files (a crash found by the fuzzer
# is added to tests/fuzz/corpus and stays a test here).
add_executable(fuzz_regression fuzz/fuzz_regression.cpp fuzz/problem_fuzz.cpp)
target_link_libraries(fuzz_regression PRIVATE ftstune::app)
add_test(NAME fuzz_regression COMMAND fuzz_regression ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus ${PROJECT_SOURCE_DIR}/problems)
