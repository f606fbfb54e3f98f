// ftstune: tune and verify finite-time-stable tracking controllers on SE(3).
#include <CLI/CLI.hpp>
#include <iostream>

#include "cli/command.hpp"
#include "ftstune_version.hpp"

int main(int argc, char** argv) {
  using namespace ftstune;
  CLI::App app{"ftstune " FTSTUNE_VERSION
               ": tune and verify discrete-time finite-time-stable tracking controllers on SE(3)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", FTSTUNE_VERSION);
  Commands commands;
  for (auto add : {add_simulate, add_reproduce, add_bench, add_tune, add_verify, add_tolerance, add_falsify, add_gap,
                   add_schema})
    add(app, commands);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "ftstune: error: " << e.what() << " (see --help)\n";
    return 2;
  }
  try {
    return commands.run();
  } catch (const ProblemError& e) {
    std::cerr << "ftstune: error: " << e.what() << "\n";
    return 2;
  } catch (const UsageError& e) {
    std::cerr << "ftstune: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "ftstune: error: " << e.what() << "\n";
    return 1;
  }
}
