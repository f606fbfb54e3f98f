# ftstune::tuning: cost functions over closed-loop rollouts, minimised with NLopt and Ceres;
# the [tune] section of problem files. Builds on the core (and on campaign/ for the
# failure_probability_upper requirement). The only target that
# includes Ceres' solver headers (they compile slowly).
add_library(ftstune_tuning STATIC tunables.cpp tune_schema.cpp cost.cpp requirements.cpp population.cpp tuner.cpp)
add_library(ftstune::tuning ALIAS ftstune_tuning)
target_link_libraries(ftstune_tuning PUBLIC ftstune::campaign ftstune::core PRIVATE ftstune::batch Ceres::ceres Threads::Threads)
