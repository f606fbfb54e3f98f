# ftstune::certify: certified regions. An interval scalar with outward rounding
# (elementary functions through MPFI/MPFR), interval-safe overloads of the core's branchy
# functions, centred (mean-value) forms on ceres::Jet<Interval> (header only), the branch and
# bound on the ordered executors of exec/ (threads or MPI ranks), the [certify] section, and an
# independent MPFI re-check. Builds on the core and on the executors of ftstune::exec.
add_library(ftstune_certify STATIC
  interval.cpp interval_core.cpp mp_interval.cpp branch_and_bound.cpp attitude_step.cpp position_step.cpp
  certify_schema.cpp certify.cpp)
add_library(ftstune::certify ALIAS ftstune_certify)
# The interval arithmetic needs IEEE semantics: no fast-math, no contraction of a*b+c into an
# fma behind its back (the error-free transformations rely on separately rounded operations),
# and no constant folding across rounding assumptions. PUBLIC: every translation unit that
# instantiates the interval templates (tests, the command) compiles them alike (one definition
# of each inline function). No -mfma: it would also change Eigen's double kernels in the
# certify objects, which the linker may pick for the core's code (std::fma uses glibc's
# hardware fma where the CPU has one).
target_compile_options(ftstune_certify PUBLIC -ffp-contract=off -fno-fast-math -frounding-math)
get_target_property(FTSTUNE_CERES_INCLUDES Ceres::ceres INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(ftstune_certify PUBLIC ${FTSTUNE_CERES_INCLUDES})  # ceres/jet.h only
target_link_libraries(ftstune_certify PUBLIC ftstune::core ftstune::exec ${FTSTUNE_MPFI_LIB} ${FTSTUNE_MPFR_LIB} ${FTSTUNE_GMP_LIB}
                      Threads::Threads PRIVATE nlohmann_json::nlohmann_json)
