// ftstune: tune and verify finite-time-stable tracking controllers on SE(3).
#include <CLI/CLI.hpp>
#include <iostream>

#include "commands.hpp"
#include "ftstune_version.hpp"

using namespace ftstune;

namespace {
void add_problem_options(CLI::App* cmd, ProblemArgs& p, bool positional_optional) {
  auto* opt = cmd->add_option("PROBLEM", p.problem, "problem file (TOML)");
  if (!positional_optional) opt->required();
  cmd->add_option("--set", p.sets, "override a problem field: section.key=value (repeatable)")
      ->take_all()
      ->allow_extra_args(false);
  cmd->add_option("--dt", p.dt, "time step (s); sets scenario.dt");
  cmd->add_option("--tf", p.tf, "horizon (s); sets scenario.tf");
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ftstune " FTSTUNE_VERSION
               ": tune and verify discrete-time finite-time-stable tracking controllers on SE(3)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", FTSTUNE_VERSION);

  SimulateArgs sim;
  auto* simulate = app.add_subcommand("simulate", "run one closed loop; write trajectory.csv and summary.json");
  add_problem_options(simulate, sim.problem, false);
  simulate->add_option("--scheme", sim.scheme, "discrete | continuous")
      ->check(CLI::IsMember({"discrete", "continuous"}));
  simulate->add_option("--plant", sim.plant, "lgvi (the discrete model, eq 15) | cvode (continuous plant, SUNDIALS CVODE)")
      ->check(CLI::IsMember({"lgvi", "cvode"}));
  simulate->add_option("--mode", sim.mode, "with --plant cvode: sampled (zero-order hold) | continuous (law inside the ODE)")
      ->check(CLI::IsMember({"sampled", "continuous"}));
  simulate->add_option("--out", sim.out, "output directory")->required();

  ReproduceArgs rep;
  auto* reproduce = app.add_subcommand(
      "reproduce", "the paper's study: both schemes, every (dt, T) of the study, both couplings, beside Table 1");
  add_problem_options(reproduce, rep.problem, true);
  reproduce->add_option("--out", rep.out, "directory for each run's trajectory and summary, and the report (figures, report.md)");
  reproduce->add_option("--json", rep.json, "write the runs as JSON");
  reproduce->add_flag("--quiet", rep.quiet, "no progress lines on stderr");

  ReportArgs rpt;
  auto* reportcmd = app.add_subcommand("report", "the paper's study as figures (gnuplot) and report.md");
  add_problem_options(reportcmd, rpt.problem, true);
  reportcmd->add_option("--out", rpt.out, "report directory (default results/report)");
  reportcmd->add_flag("--quiet", rpt.quiet, "no progress lines on stderr");

  BenchArgs bench;
  auto* benchmark = app.add_subcommand("bench", "time the problem's rollout and count heap allocations");
  add_problem_options(benchmark, bench.problem, true);
  benchmark->add_option("--scheme", bench.scheme, "discrete | continuous")
      ->check(CLI::IsMember({"discrete", "continuous"}));
  benchmark->add_option("--plant", bench.plant, "lgvi | cvode (sampled-data, the problem's [cvode] settings)")
      ->check(CLI::IsMember({"lgvi", "cvode"}));
  benchmark->add_flag("--cost", bench.cost, "time the tuning cost of the problem's [tune]: evaluations/s on 1 and 2 threads, Jet vs double");
  benchmark->add_option("--repeats", bench.repeats, "timed rollouts (after 5 warm-up runs)")
      ->check(CLI::PositiveNumber);

  TuneArgs tune;
  auto* tunecmd = app.add_subcommand("tune", "tune the gains of the problem's [tune] section with NLopt or Ceres");
  add_problem_options(tunecmd, tune.problem, false);
  tunecmd->add_option("--optimizer", tune.optimizer, "nlopt:NAME (e.g. nlopt:LN_BOBYQA, nlopt:GN_CRS2_LM, nlopt:G_MLSL_LDS) | ceres | ceres:numeric");
  tunecmd->add_option("--max-evals", tune.max_evals, "evaluation budget (NLopt) / iterations (Ceres)")->check(CLI::PositiveNumber);
  tunecmd->add_option("--time-limit", tune.time_limit, "wall-time limit (s)")->check(CLI::PositiveNumber);
  tunecmd->add_option("--seed", tune.seed, "seed of NLopt's stochastic algorithms");
  tunecmd->add_option("--threads", tune.threads, "threads for scenario rollouts (0: all cores)")->check(CLI::NonNegativeNumber);
  tunecmd->add_option("--out", tune.out, "write the tuned problem file here (atomically)");
  tunecmd->add_option("--json", tune.json, "write the history (evaluation, cost, parameters) as JSON");
  tunecmd->add_flag("--quiet", tune.quiet, "no progress lines on stderr");

  VerifyArgs ver;
  auto* verifycmd = app.add_subcommand(
      "verify", "Lyapunov increments, decrease rates and convergence for each scheme, (dt, T), plant and coupling");
  add_problem_options(verifycmd, ver.problem, false);
  verifycmd->add_option("--json", ver.json, "write the runs as JSON");
  verifycmd->add_flag("!--no-cvode", ver.cvode, "skip the CVODE sampled-data plant");
  verifycmd->add_flag("--quiet", ver.quiet, "no progress lines on stderr");

  ToleranceArgs tol;
  auto* tolcmd = app.add_subcommand("tolerance", "the disturbance bound of eq (82) against the tolerance the closed loop shows");
  add_problem_options(tolcmd, tol.problem, false);
  tolcmd->add_option("--s-max", tol.s_max, "s_max of the neighbourhood N (81)")->required();
  tolcmd->add_option("--psi-max", tol.psi_max, "Psi_max of N (81), < 1")->required();
  tolcmd->add_option("--random-runs", tol.random_runs, "Monte Carlo runs (seeds seed, seed+1, ...)")->check(CLI::PositiveNumber);
  tolcmd->add_option("--seed", tol.seed, "first seed of the random disturbances");
  tolcmd->add_option("--threads", tol.threads, "threads (0: all cores)")->check(CLI::NonNegativeNumber);
  tolcmd->add_option("--json", tol.json, "write the result as JSON");

  FalsifyArgs fal;
  auto* falcmd = app.add_subcommand("falsify", "worst-case search over initial conditions and a constant torque");
  add_problem_options(falcmd, fal.problem, false);
  falcmd->add_option("--scheme", fal.scheme, "discrete | continuous")->check(CLI::IsMember({"discrete", "continuous"}));
  falcmd->add_option("--objective", fal.objective, "dV_max | final_error | settling_time")
      ->check(CLI::IsMember({"dV_max", "final_error", "settling_time"}));
  falcmd->add_option("--optimizer", fal.optimizer, "nlopt:GN_... global algorithm (then an LN_BOBYQA polish)");
  falcmd->add_option("--budget", fal.budget, "rollouts in all (the random baseline gets the same)")->check(CLI::PositiveNumber);
  falcmd->add_option("--seed", fal.seed, "seed of the search and of the baseline");
  falcmd->add_option("--rotation-center", fal.rotation_center, "centre of the rotation-vector box (3 numbers)")->expected(3);
  falcmd->add_option("--rotation-max", fal.rotation_max, "half-width of the rotation-vector box (rad)");
  falcmd->add_option("--omega-max", fal.omega_max, "initial angular velocity box (rad/s)");
  falcmd->add_option("--position-max", fal.position_max, "initial position error box (m)");
  falcmd->add_option("--velocity-max", fal.velocity_max, "initial velocity error box (m/s)");
  falcmd->add_option("--torque-max", fal.torque_max, "constant torque disturbance box (N m; 0: not searched)");
  falcmd->add_option("--out", fal.out, "write the worst case as a problem file that simulate replays");

  GapArgs gap;
  auto* gapcmd = app.add_subcommand(
      "gap", "the discretisation gap: each scheme on the LGVI model and on the CVODE plant (sampled-data), per (dt, T)");
  add_problem_options(gapcmd, gap.problem, false);
  gapcmd->add_option("--json", gap.json, "write the table as JSON");
  gapcmd->add_flag("--quiet", gap.quiet, "no progress lines on stderr");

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
    if (*simulate) return cmd_simulate(sim);
    if (*reproduce) return cmd_reproduce(rep);
    if (*reportcmd) return cmd_report(rpt);
    if (*benchmark) return cmd_bench(bench);
    if (*gapcmd) return cmd_gap(gap);
    if (*tunecmd) return cmd_tune(tune);
    if (*verifycmd) return cmd_verify(ver);
    if (*tolcmd) return cmd_tolerance(tol);
    if (*falcmd) return cmd_falsify(fal);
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
  return 2;
}
