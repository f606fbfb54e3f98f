// ftstune: tune and verify finite-time-stable tracking controllers on SE(3).
#include <CLI/CLI.hpp>
#include <csignal>
#include <iostream>
#include <new>

#include "cli/command.hpp"
#include "cli/outputs.hpp"
#include "cli/parallel.hpp"
#include "ftstune_version.hpp"
#include "src/interrupt.hpp"

namespace {
/// The first SIGINT/SIGTERM asks the computation to stop at its next check; a second one
/// gets the default action (the process ends at once).
void on_signal(int sig) {
  ftstune::interrupt_signal().store(sig);
  std::signal(sig, SIG_DFL);
}
/// The paths a command reads or writes (PROBLEM, DIRS, --out, --json, --check) must be
/// non-empty and free of control characters: "" is not the current folder, and a newline
/// would split every message that names the path. Returns the rule broken, or "".
std::string bad_path_argument(const CLI::App& app) {
  for (const CLI::App* sub : app.get_subcommands())
    for (const CLI::Option* o : sub->get_options()) {
      const std::string name = o->get_name();
      if (name != "PROBLEM" && name != "DIRS" && name != "--out" && name != "--json" && name != "--check") continue;
      for (const std::string& v : o->results()) {
        if (v.empty()) return name + ": an empty path (name a file or folder)";
        for (unsigned char ch : v)
          if (ch < 0x20 || ch == 0x7f) return name + ": the path contains a control character (a newline or tab?)";
      }
    }
  return "";
}
}  // namespace

int main(int argc, char** argv) {
  using namespace ftstune;
  for (int i = 0; i < argc; ++i) command_line() += (i ? " " : "") + std::string(argv[i]);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  CLI::App app{"ftstune " FTSTUNE_VERSION
               ": tune and verify discrete-time finite-time-stable tracking controllers on SE(3)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", FTSTUNE_VERSION);
  Commands commands;
  for (auto add : {add_simulate, add_reproduce, add_bench, add_tune, add_verify, add_tolerance, add_falsify, add_gap,
                   add_margins, add_schema, add_campaign, add_certify})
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
    std::cerr << "ftstune: error: " << shorten(e.what(), 300) << " (see --help)\n";
    return 2;
  }
  if (const std::string rule = bad_path_argument(app); !rule.empty()) {
    std::cerr << "ftstune: error: " << rule << "\n";
    return 2;
  }
  // under MPI every rank ends MPI after the command, whatever the command did
  const int code = [&]() -> int {
    try {
      return commands.run();
    } catch (const InputError& e) {  // ProblemError, UsageError (src/errors.hpp): bad input
      std::cerr << "ftstune: error: " << e.what() << "\n";
      return 2;
    } catch (const exec::RankLost& e) {
      // a rank of the MPI job went silent: MPI_Finalize would wait for it forever
      std::cerr << "ftstune: error: " << e.what() << "\n";
      abort_mpi(3);
      return 3;
    } catch (const Interrupted& e) {
      const int sig = interrupt_signal().load();
      std::cerr << "ftstune: " << e.what() << " (signal " << sig << "); " << output_ledger().describe() << "\n";
      return sig > 0 ? 128 + sig : 130;  // 130 for SIGINT, 143 for SIGTERM, as a shell reports them
    } catch (const std::bad_alloc&) {
      std::cerr << "ftstune: error: out of memory; " << output_ledger().describe() << "\n";
      return 1;
    } catch (const std::exception& e) {
      std::cerr << "ftstune: error: " << e.what() << "\n";
      return 1;
    }
  }();
  finish_mpi();
  return code;
}
