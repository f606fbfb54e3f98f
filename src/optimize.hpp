#pragma once
// Derivative-free optimiser driver (NLopt) shared by tuning and verify (falsification), with
// Ceres-like results: settings in, a result out (status, termination, evaluations, best
// point), never an exception through the library's callbacks.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "src/status.hpp"

namespace ftstune {

struct OptimizeSettings {
  long max_evals = 2000;      // objective evaluations (NLopt) / iterations (Ceres)
  double time_limit = 300;    // s
  double xtol_rel = 1e-8;
  double ftol_rel = 1e-12;
  std::uint64_t seed = 1;     // NLopt's stochastic algorithms (nlopt_srand)
  std::string local = "LN_BOBYQA";  // local optimiser of G_MLSL*, AUGLAG*
  /// called when the best cost improves: (evaluations, best cost, elapsed seconds)
  std::function<void(long, double, double)> progress;
};

struct HistoryEntry {
  long evaluation;
  double cost;
  std::vector<double> x;
};

struct OptimizeResult {
  std::vector<double> x;      // best point found
  double cost = 0;            // its cost
  long evaluations = 0;
  double seconds = 0;
  std::string termination;    // NLopt result name / Ceres termination type
  Status status;              // ok: the best point is a result (also when roundoff-limited or
                              // stopped by a limit; the message says which); else solver_failed
  std::vector<HistoryEntry> history;

  bool usable() const { return status.ok(); }
};

/// Inequality constraints g_i(x) <= 0, i < m, evaluated together (one call fills all m).
struct InequalityConstraints {
  int m = 0;
  std::function<void(const std::vector<double>& x, double* g)> eval;
  double tol = 1e-6;  // NLopt's tolerance on each g_i
};

/// "" when `name` is an NLopt algorithm nlopt_minimize takes (derivative-free), else the
/// rule it breaks ("unknown NLopt algorithm ...", "... needs gradients").
std::string nlopt_algorithm_rule(const std::string& name);

/// Minimises f over the box [lower, upper] with the NLopt algorithm of that name
/// (e.g. "LN_BOBYQA", "GN_CRS2_LM", "G_MLSL_LDS"). Derivative-based (LD_/GD_) names and
/// unknown names throw UsageError (use Ceres for gradients). A non-finite or
/// throwing objective is handed to NLopt as 1e300. `constraints` (may be null): an
/// algorithm that cannot take them (BOBYQA, SBPLX, ...) throws UsageError naming
/// those that can (LN_COBYLA, GN_ISRES, AUGLAG); the result's x is then the best cost NLopt
/// saw, and the caller picks the best feasible point itself (NLopt does not track it).
OptimizeResult nlopt_minimize(const std::string& algorithm, const std::function<double(const std::vector<double>&)>& f,
                              const std::vector<double>& x0, const std::vector<double>& lower,
                              const std::vector<double>& upper, const OptimizeSettings& s,
                              const InequalityConstraints* constraints = nullptr);

}  // namespace ftstune
