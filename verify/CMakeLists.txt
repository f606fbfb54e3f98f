# ftstune::verify: Lyapunov analysis of rollouts, the disturbance bound of eq (82) and its
# measurement, worst-case searches. Builds on the core and on the executors of exec/:
# falsify's search and baseline and tolerance's bisections run as independent tasks on threads
# or MPI ranks (exec::map_tasks); falsify's random baseline flies through the rollout engine
# (batch/engine.hpp).
add_library(ftstune_verify STATIC analysis.cpp basin.cpp study.cpp tolerance.cpp falsify.cpp margins.cpp)
add_library(ftstune::verify ALIAS ftstune_verify)
target_link_libraries(ftstune_verify PUBLIC ftstune::core ftstune::exec PRIVATE ftstune::batch)
