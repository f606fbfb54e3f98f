# The command line, on top of everything: build/ftstune.
configure_file(version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/ftstune_version.hpp @ONLY)
add_executable(ftstune main.cpp commands.cpp study.cpp report.cpp output.cpp alloc_counter.cpp)
target_include_directories(ftstune PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(ftstune PRIVATE ftstune::tuning ftstune::verify ftstune::core CLI11::CLI11 nlohmann_json::nlohmann_json)
set_target_properties(ftstune PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
