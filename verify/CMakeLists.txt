# ftstune::verify: Lyapunov increments and run figures, on top of the core.
add_library(ftstune_verify STATIC increments.cpp analysis.cpp tolerance.cpp falsify.cpp)
add_library(ftstune::verify ALIAS ftstune_verify)
target_include_directories(ftstune_verify PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ftstune_verify PUBLIC ftstune::core)
