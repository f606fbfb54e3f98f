# ftstune::tuning: cost functions over closed-loop rollouts, minimised with NLopt and Ceres.
# The only target that includes Ceres' solver headers (they compile slowly).
add_library(ftstune_tuning STATIC cost.cpp tuner.cpp)
add_library(ftstune::tuning ALIAS ftstune_tuning)
target_include_directories(ftstune_tuning PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ftstune_tuning PUBLIC ftstune::verify ftstune::core PRIVATE Ceres::ceres Threads::Threads)
