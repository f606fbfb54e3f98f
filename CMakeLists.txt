cmake_minimum_required(VERSION 3.20)
project(ftstune VERSION 0.1.0 LANGUAGES C CXX)

# Finite-time-stable tracking controllers on SE(3): model, laws, rollouts (src/),
# Monte Carlo campaigns (campaign/), verification (verify/), tuning (tuning/), certified regions
# (certify/), command line (cli/), Python module (python/), tests (tests/).

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# every static library of ours is also linked into a shared object (libftstune.so, the Python module)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
include(GNUInstallDirs)

option(FTSTUNE_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(FTSTUNE_BUILD_TESTS "Build the Catch2 test suite" ON)
option(FTSTUNE_FUZZ "Build the libFuzzer target fuzz_problem (needs clang)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

# -ffp-contract=off: a SIMD lane (batch/) must add and multiply exactly as the scalar code does;
# GCC would otherwise fuse a*b+c wherever -mfma allows. The baseline x86-64 build has no FMA
# instructions, so this changes no bit of the scalar results.
add_compile_options(-Wall -Wextra -ffp-contract=off)
if(FTSTUNE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
# The hot loops (src/rollout.cpp, the SIMD kernels) are compiled at -O3 (measured: the lanes 1.4x
# faster than at -O2). A sanitizer build keeps its build type's level there: it checks the same
# code, and -O3 under the sanitizers only adds compile time to CI.
if(FTSTUNE_SANITIZE)
  set(FTSTUNE_HOT_LOOP_OPT "")
else()
  set(FTSTUNE_HOT_LOOP_OPT -O3)
endif()

include(cmake/Dependencies.cmake)
include(cmake/Python.cmake)

add_subdirectory(src)
add_subdirectory(batch)
add_subdirectory(exec)
add_subdirectory(campaign)
add_subdirectory(verify)
add_subdirectory(tuning)
add_subdirectory(certify)
add_subdirectory(cli)
add_subdirectory(embed)
if(FTSTUNE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(FTSTUNE_PYTHON)
  add_subdirectory(python)
endif()
include(cmake/Install.cmake)

# The problem loader and --set under libFuzzer, with address and undefined-behaviour
# sanitizers: the loader's sources only (no solver is linked). Run it with
#   build-fuzz/fuzz_problem -max_total_time=60 CORPUS tests/fuzz/corpus problems
if(FTSTUNE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "FTSTUNE_FUZZ needs clang: CXX=clang++ cmake ... -DFTSTUNE_FUZZ=ON")
  endif()
  configure_file(cli/version.hpp.in ${CMAKE_BINARY_DIR}/fuzz/ftstune_version.hpp @ONLY)
  add_executable(fuzz_problem tests/fuzz/fuzz_main.cpp tests/fuzz/problem_fuzz.cpp
    src/schema.cpp src/problem_document.cpp src/problem_schema.cpp src/problem_io.cpp
    tuning/tunables.cpp tuning/tune_schema.cpp campaign/campaign_schema.cpp certify/certify_schema.cpp cli/problem_file.cpp
    src/atomic_file.cpp src/min_snap.cpp src/trajectory_csv.cpp cli/certificate_file.cpp)
  target_include_directories(fuzz_problem PRIVATE ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/fuzz)
  target_compile_options(fuzz_problem PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
  target_link_options(fuzz_problem PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_problem PRIVATE Eigen3::Eigen tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json)
endif()

# The campaign benchmark (not built by default, not a test):
#   cmake --build build --target campaign_bench && build/campaign_bench problems/paper-helix-campaign.toml 4000 5
add_executable(campaign_bench EXCLUDE_FROM_ALL bench/campaign_bench.cpp)
target_link_libraries(campaign_bench PRIVATE ftstune::app)
set_target_properties(campaign_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
