#pragma once
// The command-line commands. Each returns the process exit code: 0 ok, 1 numerical
// failure (with the status printed), 2 bad input (thrown as ProblemError/UsageError).

#include <cmath>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "problem.hpp"

namespace ftstune {

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ProblemArgs {
  std::string problem;                 // path; empty = the built-in default problem file
  std::vector<std::string> sets;       // --set section.key=value
  std::optional<double> dt, tf;        // --dt, --tf
};

struct SimulateArgs {
  ProblemArgs problem;
  std::string scheme = "discrete";
  std::string plant = "lgvi";   // lgvi | cvode
  std::string mode;             // sampled | continuous (cvode); empty = the problem's cvode.mode
  std::string out;
};

struct TuneArgs {
  ProblemArgs problem;
  std::string optimizer = "nlopt:LN_SBPLX";
  long max_evals = 2000;
  double time_limit = 300;
  std::uint64_t seed = 1;
  int threads = 0;  // 0: hardware concurrency
  std::string out, json;
  bool quiet = false;
};

struct VerifyArgs {
  ProblemArgs problem;
  std::string json;
  bool cvode = true;  // include the CVODE sampled-data plant
  bool quiet = false;
};

struct ToleranceArgs {
  ProblemArgs problem;
  double s_max = 0, psi_max = 0;
  int random_runs = 16;
  std::uint64_t seed = 1;
  int threads = 0;
  std::string json;
};

struct FalsifyArgs {
  ProblemArgs problem;
  std::string scheme = "discrete";
  std::string objective = "dV_max";
  std::string optimizer = "nlopt:GN_CRS2_LM";
  long budget = 400;
  std::uint64_t seed = 1;
  std::vector<double> rotation_center;
  double rotation_max = M_PI, omega_max = 1.0, position_max = 1.0, velocity_max = 0.5, torque_max = 0.0;
  std::string out;
};

struct GapArgs {
  ProblemArgs problem;
  std::string json;
  bool quiet = false;
};

struct ReproduceArgs {
  ProblemArgs problem;
  std::string out;
  std::string json;
  bool quiet = false;
};

struct ReportArgs {
  ProblemArgs problem;
  std::string out = "results/report";
  bool quiet = false;
};

struct BenchArgs {
  ProblemArgs problem;
  std::string scheme = "discrete";
  std::string plant = "lgvi";
  int repeats = 200;
  bool cost = false;  // time the tuning cost instead (needs [tune])
};

/// Loads the problem (default problems/paper-helix.toml), applying --set, --dt, --tf.
Problem load_with_overrides(const ProblemArgs& a);
Scheme parse_scheme(const std::string& s);
/// A file of the source tree: `relative` if it exists from the working directory,
/// else under the source directory the tool was built from.
std::string source_file(const std::string& relative);

int cmd_simulate(const SimulateArgs& a);
int cmd_reproduce(const ReproduceArgs& a);
int cmd_report(const ReportArgs& a);
int cmd_bench(const BenchArgs& a);
int cmd_gap(const GapArgs& a);
int cmd_tune(const TuneArgs& a);
int cmd_verify(const VerifyArgs& a);
int cmd_tolerance(const ToleranceArgs& a);
int cmd_falsify(const FalsifyArgs& a);

}  // namespace ftstune
