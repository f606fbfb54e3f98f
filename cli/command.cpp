#include "cli/command.hpp"

#include <iostream>

#include "src/plausibility.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>

#include "ftstune_version.hpp"
#include "src/thread_pool.hpp"

namespace ftstune {
namespace fs = std::filesystem;

void add_problem_options(CLI::App* cmd, ProblemArgs& p, bool optional_problem) {
  auto* opt = cmd->add_option("PROBLEM", p.problem, "problem file (TOML)");
  if (!optional_problem) opt->required();
  cmd->add_option("--set", p.sets, "override a problem field: section.key=value (repeatable)")
      ->take_all()
      ->allow_extra_args(false);
  cmd->add_option("--dt", p.dt, "time step (s); sets scenario.dt")->check(finite_number());
  cmd->add_option("--tf", p.tf, "horizon (s); sets scenario.tf")->check(finite_number());
  cmd->add_flag("--strict", p.strict, "refuse a problem with plausibility warnings (exit 2)");
}

namespace {
/// The folder of the binary holding this code: bin/ for the command line, the Python
/// module's folder for the module (both link this library statically).
fs::path own_binary_folder() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<const void*>(&own_binary_folder), &info) == 0 || !info.dli_fname) return {};
  std::error_code ec;
  const fs::path p = fs::canonical(info.dli_fname, ec);
  return ec ? fs::path() : p.parent_path();
}
}  // namespace

namespace {
/// `folder` (canonical) is `root` or below it.
bool inside(const fs::path& folder, const fs::path& root) {
  std::error_code ec;
  const fs::path r = fs::weakly_canonical(root, ec);
  if (ec) return false;
  const auto [end, _] = std::mismatch(r.begin(), r.end(), folder.begin(), folder.end());
  return end == r.end();
}
}  // namespace

std::string source_file(const std::string& relative) {
  if (fs::exists(relative)) return relative;
  const fs::path bin = own_binary_folder();
  // a binary of the build tree reads the source tree it was built from; an installed one
  // (cmake/Install.cmake) only P/share/ftstune beside P/bin/ftstune or
  // P/lib/python3/dist-packages/ftstune*.so, never the builder's checkout
  if (bin.empty() || inside(bin, FTSTUNE_BUILD_DIR)) {
    const fs::path p = fs::path(FTSTUNE_SOURCE_DIR) / relative;
    if (fs::exists(p)) return p.string();
    return relative;
  }
  // P/bin/ftstune, or the module in P/lib/python3/dist-packages (missing: the error names it)
  const char* up = bin.filename() == "bin" ? "../share/ftstune" : "../../../share/ftstune";
  return (bin / up / relative).lexically_normal().string();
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
  ProblemFile pf = load_problem_file(path, sets);
  const std::vector<PlausibilityWarning> warnings = plausibility_warnings(pf.problem);
  if (a.strict && !warnings.empty()) {
    std::string all;
    for (size_t i = 1; i < warnings.size(); ++i) all += "; " + warnings[i].key + ": " + warnings[i].message;
    throw ProblemError(path + ": " + warnings.front().key + ": " + warnings.front().message + all +
                       " (--strict: plausibility warnings are errors)");
  }
  for (const PlausibilityWarning& w : warnings)
    std::cerr << "ftstune: warning: " << path << ": " << w.key << ": " << w.message << "\n";
  return pf;
}

namespace {
/// The option's text as a number, or nullopt when it is not one (CLI11 reports that itself).
std::optional<double> number_of(const std::string& s) {
  try {
    size_t used = 0;
    const double x = std::stod(s, &used);
    if (used != s.size()) return std::nullopt;
    return x;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}
std::string shortnum(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.10g", x);
  return b;
}
}  // namespace

CLI::Validator finite_at_least(double lo) {
  return CLI::Validator(
      [lo](std::string& s) -> std::string {
        const auto x = number_of(s);
        if (!x || !std::isfinite(*x) || !(*x >= lo)) return "must be a finite number >= " + shortnum(lo) + " (got " + s + ")";
        return "";
      },
      ">= " + shortnum(lo));
}

CLI::Validator finite_above(double lo) {
  return CLI::Validator(
      [lo](std::string& s) -> std::string {
        const auto x = number_of(s);
        if (!x || !std::isfinite(*x) || !(*x > lo)) return "must be a finite number > " + shortnum(lo) + " (got " + s + ")";
        return "";
      },
      "> " + shortnum(lo));
}

CLI::Validator finite_number() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        const auto x = number_of(s);
        if (!x || !std::isfinite(*x)) return "must be a finite number (got " + s + ")";
        return "";
      },
      "finite");
}

CLI::Validator integer_in(long long lo, long long hi) {
  return CLI::Validator(
      [lo, hi](std::string& s) -> std::string {
        try {
          size_t used = 0;
          const long long x = std::stoll(s, &used);
          if (used == s.size() && x >= lo && x <= hi) return "";
        } catch (const std::exception&) {
        }
        return "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "] (got " + s + ")";
      },
      "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

CLI::Validator thread_range() { return integer_in(0, max_threads()); }

}  // namespace ftstune
