#include "cli/command.hpp"

#include <cstdio>
#include <filesystem>

#include "ftstune_version.hpp"

namespace ftstune {
namespace fs = std::filesystem;

void add_problem_options(CLI::App* cmd, ProblemArgs& p, bool optional_problem) {
  auto* opt = cmd->add_option("PROBLEM", p.problem, "problem file (TOML)");
  if (!optional_problem) opt->required();
  cmd->add_option("--set", p.sets, "override a problem field: section.key=value (repeatable)")
      ->take_all()
      ->allow_extra_args(false);
  cmd->add_option("--dt", p.dt, "time step (s); sets scenario.dt");
  cmd->add_option("--tf", p.tf, "horizon (s); sets scenario.tf");
}

std::string source_file(const std::string& relative) {
  if (fs::exists(relative)) return relative;
  const fs::path p = fs::path(FTSTUNE_SOURCE_DIR) / relative;
  if (fs::exists(p)) return p.string();
  return relative;
}

ProblemFile load_problem_file(const ProblemArgs& a) {
  std::vector<std::string> sets = a.sets;
  auto num = [](double x) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", x);
    std::string s(buf);
    if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
    return s;
  };
  if (a.dt) sets.push_back("scenario.dt=" + num(*a.dt));
  if (a.tf) sets.push_back("scenario.tf=" + num(*a.tf));
  const std::string path = a.problem.empty() ? source_file("problems/paper-helix.toml") : a.problem;
  return load_problem_file(path, sets);
}

void ensure_dir(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw UsageError(dir + ": cannot create the output directory (" + ec.message() + ")");
}

}  // namespace ftstune
