// ftstune simulate: one closed loop on the LGVI model or the CVODE plant; writes
// trajectory.csv and summary.json.
#include <filesystem>
#include <iostream>
#include <memory>

#include "cli/command.hpp"
#include "cli/format.hpp"
#include "cli/output.hpp"
#include "cli/outputs.hpp"
#include "cli/results.hpp"
#include "src/cvode_plant.hpp"
#include "src/rollout.hpp"
#include "src/run_summary.hpp"

namespace ftstune {
namespace fs = std::filesystem;
namespace {

struct SimulateArgs {
  ProblemArgs problem;
  std::string scheme = "discrete";
  std::string plant = "lgvi";   // lgvi | cvode
  std::string mode;             // sampled | continuous (cvode); empty = the problem's cvode.mode
  std::string out;
};

int run(const SimulateArgs& a) {
  Outputs out("simulate");
  const ProblemFile pf = load_problem_file(a.problem);
  out.directory(a.out);
  const Problem& pb = pf.problem;
  const SimulationRun run = run_simulation(pb, a.scheme, a.plant, a.mode);
  const Scheme scheme = run.scheme;
  const bool cvode = run.cvode;
  const CvodeMode mode = run.mode;
  const CvodeStats& stats = run.stats;
  const RolloutResult& res = run.res;
  const RolloutWorkspace<double>& ws = run.ws;
  const RunSummary& s = run.summary;
  const nlohmann::json& j = run.json;
  out.put((fs::path(a.out) / "trajectory.csv").string(), trajectory_csv(ws, res.rows));
  out.put((fs::path(a.out) / "summary.json").string(), j.dump(2) + "\n");
  out.commit(std::string("run status: ") + to_string(res.status));
  std::cout << "scheme " << to_string(scheme) << ", coupling " << to_string(pb.options.coupling) << ", dt "
            << pb.scenario.dt << " s, T " << pb.scenario.tf << " s: " << to_string(res.status);
  if (!res.ok()) std::cout << " at step " << res.step << " (" << res.status.message() << ")";
  std::cout << "\n  final position error " << sci(s.final_position_error) << " m, attitude error "
            << sci(s.final_attitude_error) << " rad, dV_max " << sci(s.total.dV_max) << ", settling time "
            << (s.settling_time ? fixed(*s.settling_time) + " s" : std::string("not reached")) << "\n";
  if (cvode)
    std::cout << "  CVODE (" << to_string(mode) << ", " << to_string(pb.cvode.method) << ", rtol " << pb.cvode.rtol
              << "): " << stats.steps << " steps, " << stats.rhs_evals << " RHS evaluations, "
              << stats.error_test_failures << " error-test failures, " << stats.restarts
              << " restarts; max |R^T R - I| " << sci(stats.max_orthogonality_error, 1)
              << (stats.converged_early ? "; stopped at V < v_stop, t = " + fixed(stats.stop_time, 4) : "") << "\n";
  std::cout << "  wrote " << (fs::path(a.out) / "trajectory.csv").string() << " and "
            << (fs::path(a.out) / "summary.json").string() << "\n";
  if (!res.ok()) {
    std::cerr << "ftstune: " << to_string(res.status) << " at step " << res.step << ": " << res.status.message() << "\n";
    return 1;
  }
  if (!s.total.determined() || !s.own.determined()) {  // summary.json says "undetermined" too
    const std::string why = (s.total.determined() ? s.own : s.total).why_undetermined();
    std::cout << "  UNDETERMINED: " << why << "\n";
    std::cerr << "ftstune: undetermined: " << why << "\n";
    return 1;
  }
  return 0;
}

}  // namespace

void add_simulate(CLI::App& app, Commands& c) {
  auto a = std::make_shared<SimulateArgs>();
  auto* cmd = app.add_subcommand("simulate", "run one closed loop; write trajectory.csv and summary.json");
  add_problem_options(cmd, a->problem, false);
  cmd->add_option("--scheme", a->scheme, "discrete | continuous")->check(CLI::IsMember(enum_choices<Scheme>()));
  cmd->add_option("--plant", a->plant, "lgvi (the discrete model, eq 15) | cvode (continuous plant, SUNDIALS CVODE)")
      ->check(CLI::IsMember({"lgvi", "cvode"}));
  cmd->add_option("--mode", a->mode, "with --plant cvode: sampled (zero-order hold) | continuous (law inside the ODE)")
      ->check(CLI::IsMember(enum_choices<CvodeMode>()));
  cmd->add_option("--out", a->out, "output directory")->required();
  c.add(cmd, [a] { return run(*a); });
}

}  // namespace ftstune
