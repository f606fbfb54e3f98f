#pragma once
// The paper's Table 1 (data/table1.csv) and how a measured ΔV_max is classed against it.

#include <string>
#include <vector>

#include "src/problem.hpp"
#include "src/run_summary.hpp"

namespace ftstune {

struct PaperRow {
  std::string scheme;
  double dt, tf, dV_max;
};

/// Reads scheme,dt,tf,dV_max rows ('#' lines are comments); throws std::runtime_error naming the line.
std::vector<PaperRow> read_table1(const std::string& path);
const PaperRow* find_paper_row(const std::vector<PaperRow>& t, Scheme s, double dt, double tf);

/// The study is the paper's (section 8): the helix, and a (scheme, dt, T) of scenario.study is a row of
/// Table 1. Only then do reproduce and report speak of Table 1 and the paper's figures.
bool is_paper_study(const Problem& base, const std::vector<PaperRow>& table);

/// The paper reads a ΔV_max of rounding size as "negligible (to machine precision)".
/// Its values are 1e-15..1e-25 (discrete) and 2e-5..1.8 (continuous); 1e-12 separates them.
inline bool paper_is_rounding(double dV) { return dV < 1e-12; }

/// The paper's sense: ΔV_max negligible against the run's V ("to machine precision").
inline std::string measured_class(const RunSummary& s) {
  if (!s.result.ok()) return to_string(s.result.status);
  if (!s.total.determined()) return "undetermined";  // V or its noise floor not finite: no reading
  return s.total.rounding_level_of_run() ? "rounding" : "significant";
}

}  // namespace ftstune
