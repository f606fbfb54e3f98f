# A C program flying ftstune's controller (the C ABI, ftstune/controller.h) against its own plant.
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<ftstune's install prefix> && cmake --build build
#   build/fly_c [PROBLEM]     (default: the installed problems/paper-helix.toml)
cmake_minimum_required(VERSION 3.20)
project(fly_c LANGUAGES C)
find_package(ftstune CONFIG REQUIRED)
add_executable(fly_c fly.c)
target_link_libraries(fly_c PRIVATE ftstune::ftstune m)
target_compile_definitions(fly_c PRIVATE FTSTUNE_DEFAULT_PROBLEM="${ftstune_DATA_DIR}/problems/paper-helix.toml")
