# ftstune::core: the model and the laws, rollouts, problem files (the schema), the CVODE
# plant, and thin drivers of NLopt and a thread pool (shared by tuning and verify).
# Depends on nothing of ours. Includes are prefixed by their layer: "src/rollout.hpp".
add_library(ftstune_core STATIC
  rollout.cpp run_summary.cpp min_snap.cpp trajectory_csv.cpp plausibility.cpp atomic_file.cpp schema.cpp problem_document.cpp problem_schema.cpp problem_io.cpp cvode_plant.cpp cvode_solver.cpp cvode_continuous.cpp nlopt_minimize.cpp thread_pool.cpp)
add_library(ftstune::core ALIAS ftstune_core)
target_include_directories(ftstune_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ftstune_core
  PUBLIC Eigen3::Eigen
  PRIVATE tomlplusplus::tomlplusplus SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared
          SUNDIALS::sunmatrixdense_shared SUNDIALS::sunlinsoldense_shared NLopt::nlopt Threads::Threads)
set_source_files_properties(rollout.cpp PROPERTIES COMPILE_OPTIONS "${FTSTUNE_HOT_LOOP_OPT}")
