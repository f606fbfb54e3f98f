cmake_minimum_required(VERSION 3.20)
project(ftstune VERSION 0.1.0 LANGUAGES CXX)

# Finite-time-stable tracking controllers on SE(3): model, laws, rollouts (src/),
# verification (verify/), tuning (tuning/), command line (cli/), tests (tests/).

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(FTSTUNE_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(FTSTUNE_BUILD_TESTS "Build the Catch2 test suite" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

add_compile_options(-Wall -Wextra)
if(FTSTUNE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

include(cmake/Dependencies.cmake)

add_subdirectory(src)
add_subdirectory(verify)
add_subdirectory(tuning)
add_subdirectory(cli)
if(FTSTUNE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
