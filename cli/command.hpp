#pragma once
// What every command shares: the problem options (PROBLEM, --set, --dt, --tf), the
// registry main() dispatches through, and the exit-code convention: 0 ok, 1 numerical
// failure (with the status printed), 2 bad input (an InputError: ProblemError, UsageError;
// src/errors.hpp), mapped in one place, cli/main.cpp.

#include <CLI/CLI.hpp>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "cli/problem_file.hpp"
#include "src/errors.hpp"

namespace ftstune {

struct ProblemArgs {
  std::string problem;                 // path; empty = the built-in default problem file
  std::vector<std::string> sets;       // --set section.key=value
  std::optional<double> dt, tf;        // --dt, --tf
  bool strict = false;                 // --strict: plausibility warnings are errors
};

/// Adds PROBLEM (required unless `optional_problem`), --set, --dt, --tf to a command.
void add_problem_options(CLI::App* cmd, ProblemArgs& p, bool optional_problem);

/// Loads the problem file (default problems/paper-helix.toml), applying --set, --dt, --tf;
/// prints its plausibility warnings to stderr, or with --strict refuses it (ProblemError).
ProblemFile load_problem_file(const ProblemArgs& a);

/// A file of the source tree (problems/, data/): `relative` if it exists from the working
/// directory, else, for a binary of the build tree, under the source directory it was built
/// from, and for an installed one under the share/ftstune installed beside it (never the
/// builder's source tree).
std::string source_file(const std::string& relative);

/// Validators of numeric options: finite and in range, else CLI11's exit-2 error naming
/// the option and the rule (short: never DBL_MAX printed in full).
CLI::Validator finite_at_least(double lo);   // finite, >= lo
CLI::Validator finite_above(double lo);      // finite, > lo
CLI::Validator finite_number();
CLI::Validator integer_in(long long lo, long long hi);
/// --threads: 0 (all cores) .. max_threads().
CLI::Validator thread_range();

/// The subcommands and what runs each: every cmd_*.cpp adds itself with add_<name>().
class Commands {
 public:
  void add(CLI::App* sub, std::function<int()> run) { list_.emplace_back(sub, std::move(run)); }
  /// Runs the subcommand that was parsed; 2 when none was.
  int run() const {
    for (const auto& [sub, run] : list_)
      if (*sub) return run();
    return 2;
  }

 private:
  std::vector<std::pair<CLI::App*, std::function<int()>>> list_;
};

void add_simulate(CLI::App& app, Commands& c);
void add_reproduce(CLI::App& app, Commands& c);  // reproduce and report
void add_bench(CLI::App& app, Commands& c);
void add_tune(CLI::App& app, Commands& c);
void add_verify(CLI::App& app, Commands& c);
void add_tolerance(CLI::App& app, Commands& c);
void add_falsify(CLI::App& app, Commands& c);
void add_gap(CLI::App& app, Commands& c);
void add_margins(CLI::App& app, Commands& c);
void add_certify(CLI::App& app, Commands& c);
void add_schema(CLI::App& app, Commands& c);
void add_campaign(CLI::App& app, Commands& c);  // campaign and merge

}  // namespace ftstune
