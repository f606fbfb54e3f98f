# The command line, on top of everything: the library ftstune::app (problem files as a
# whole, outputs, the report, one file per command) and the executable build/ftstune.
configure_file(version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/ftstune_version.hpp @ONLY)
add_library(ftstune_app STATIC
  command.cpp problem_file.cpp output.cpp outputs.cpp process.cpp paper_table.cpp figures.cpp report.cpp alloc_counter.cpp
  cmd_simulate.cpp cmd_reproduce.cpp cmd_bench.cpp cmd_tune.cpp cmd_verify.cpp cmd_tolerance.cpp
  cmd_falsify.cpp cmd_gap.cpp cmd_margins.cpp cmd_schema.cpp cmd_campaign.cpp cmd_certify.cpp certificate_file.cpp certificate_claims.cpp parallel.cpp results.cpp campaign_run.cpp)
add_library(ftstune::app ALIAS ftstune_app)
target_include_directories(ftstune_app PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(ftstune_app PUBLIC ftstune::certify ftstune::tuning ftstune::verify ftstune::campaign ftstune::exec ftstune::batch ftstune::core CLI11::CLI11
                                         nlohmann_json::nlohmann_json PRIVATE tomlplusplus::tomlplusplus)
# MPI only when the build has it (FTSTUNE_WITH_MPI): cli/parallel.cpp then offers the MPI executor.
if(FTSTUNE_WITH_MPI)
  target_link_libraries(ftstune_app PUBLIC ftstune::exec_mpi)
endif()
add_executable(ftstune main.cpp)
target_link_libraries(ftstune PRIVATE ftstune::app)
set_target_properties(ftstune PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
