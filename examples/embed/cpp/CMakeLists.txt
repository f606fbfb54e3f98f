# A C++ program flying ftstune's controller (ftstune/controller.hpp) against its own plant and
# its own reference (a circle, given to the controller step by step).
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<ftstune's install prefix> && cmake --build build
#   build/fly_cpp
cmake_minimum_required(VERSION 3.20)
project(fly_cpp LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(ftstune CONFIG REQUIRED)
add_executable(fly_cpp fly.cpp)
target_link_libraries(fly_cpp PRIVATE ftstune::ftstune)
