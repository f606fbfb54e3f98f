# ftstune::core: the model and the laws (plus thin drivers of SUNDIALS and NLopt, shared by
# tuning and verify). Depends on nothing of ours.
add_library(ftstune_core STATIC rollout.cpp problem_io.cpp cvode_plant.cpp nlopt_minimize.cpp thread_pool.cpp)
add_library(ftstune::core ALIAS ftstune_core)
target_include_directories(ftstune_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ftstune_core
  PUBLIC Eigen3::Eigen
  PRIVATE tomlplusplus::tomlplusplus SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared
          SUNDIALS::sunmatrixdense_shared SUNDIALS::sunlinsoldense_shared NLopt::nlopt Threads::Threads)
