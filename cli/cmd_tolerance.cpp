// ftstune tolerance: the disturbance bound of eq (82) against the tolerance the closed loop shows.
#include <algorithm>
#include <iostream>
#include <memory>

#include "cli/command.hpp"
#include "cli/format.hpp"
#include "cli/output.hpp"
#include "cli/outputs.hpp"
#include "cli/parallel.hpp"
#include "cli/results.hpp"
#include "cli/table.hpp"
#include "ftstune_version.hpp"
#include "verify/tolerance.hpp"

namespace ftstune {
namespace {

struct ToleranceArgs : ToleranceRequest {
  ProblemArgs problem;
  std::string json;
  ParallelOptions parallel;  // its threads: ToleranceRequest::threads
};

int run(const ToleranceArgs& a) {
  Outputs out("tolerance");
  const ProblemFile pf = load_problem_file(a.problem);
  const Problem& pb = pf.problem;
  const ToleranceSettings s = tolerance_settings(a);
  // threads, or MPI ranks under mpirun: every process computes, the writer (rank 0) prints and writes
  ParallelOptions po = a.parallel;
  po.threads = a.threads;
  const std::unique_ptr<exec::Executor> ex = make_executor(po);
  collective_check(*ex, [&] { out.file(a.json); });
  if (mpi_active() && ex->is_writer()) std::cerr << "ftstune tolerance: " << ex->describe() << "\n";
  ToleranceResult r;
  r = measure_tolerance_study(pb, s, *ex);
  if (!ex->is_writer()) return 0;
  const NeighbourhoodCheck& n = r.neighbourhood;
  std::cout << "ftstune " FTSTUNE_VERSION " tolerance " << pb.source << " (discrete scheme, kl = " << pb.discrete.kl
            << ", Gamma = " << pb.discrete.Gamma << ", p = " << pb.discrete.p << ", "
            << to_string(pb.options.coupling) << ")\n"
            << "N (81): |s_K| <= " << s.s_max << ", |psi| <= " << s.psi_max << " (Psi_max < 1: yes)\n"
            << "  rays from I leaving {|s_K| <= s_max} before theta = pi: " << n.exits_before_pi << " of " << n.directions
            << (n.well_defined() ? " (a neighbourhood of I alone: well defined)"
                                 : " (it reaches another critical point: NOT well defined)")
            << "; the component around I has radius " << fixed(n.max_exit_angle, 3) << " rad"
            << "\n  rays staying inside S (58) until then: " << n.stay_in_S << " of " << n.directions
            << (n.inside_S() ? "" : " (N is not inside S x R^3 as Corollary 6.1 assumes)") << "\n"
            << "tolerated = from each of " << s.initial_conditions
            << " initial conditions (the problem's and seeded perturbations of up to " << s.ic_rotation << " rad, "
            << s.ic_omega << " rad/s), the errors are in N around I (angle <= " << fixed(r.N.theta_max, 3)
            << " rad, Q_ii >= 0" << (s.strict_S ? ", Q in S" : "") << ") from " << s.enter_by * 100
            << "% of T to the end (a sinusoid's window covers one period); bisection re-checked at "
            << s.scan.size() << " magnitudes below the one found\n\n";
  const TextTable t({Column::right_aligned("dt", 5), Column::right_aligned("T", 5),
                     Column::right_aligned("bound (82)", 10), Column::right_aligned("(87) 1/p", 9),
                     Column::right_aligned("J-weighted", 10), Column::right_aligned("steady", 9),
                     Column::right_aligned("constant", 9), Column::right_aligned("random", 9),
                     Column::right_aligned("sinusoid", 9), Column::right_aligned("const/ss", 8),
                     Column::right_aligned("ratio", 8), Column::left_aligned("verdict", 0)});
  std::cout << "torques in N m; ratio = min over the classes of empirical / bound (82); const/ss = empirical constant / "
               "steady-state prediction\n"
            << t.header();
  for (const ToleranceGrid& g : r.per_dt) {
    const auto cell = [&](const char* name) {
      const ToleranceClass* c = find_class(g.classes, name);
      return c && c->cases > 0 ? sci(c->empirical_torque, 3) + (c->non_monotone ? "*" : "") : std::string("-");
    };
    const ToleranceClass* constant = find_class(g.classes, "constant");
    std::string verdict = !g.undisturbed_enters ? "undisturbed loop does not enter N"
                          : g.holds             ? "bound holds"
                                                : "bound violated";
    std::cout << t.row({gen(g.grid.dt), gen(g.grid.tf), sci(g.readings.printed, 3), sci(g.readings.exponent_1p, 3),
                        sci(g.readings.J_weighted, 3), sci(g.steady_state_torque, 3), cell("constant"), cell("random"),
                        cell("sinusoidal"),
                        constant && g.steady_state_torque > 0 ? fixed(constant->empirical_torque / g.steady_state_torque, 3)
                                                              : "-",
                        fixed(g.ratio, 3), verdict});
  }
  std::cout << "('*': a magnitude below the bisection's result failed; the value is the largest passing one below it)\n";
  std::cout << "\nworst cases:\n";
  for (const ToleranceGrid& g : r.per_dt)
    for (const auto& c : g.classes)
      std::cout << "  dt " << gen(g.grid.dt) << " " << c.name << ": " << c.worst
                << (c.skipped ? " (" + std::to_string(c.skipped) + " at or above Nyquist not run)" : "")
                << (c.unbounded ? " (" + std::to_string(c.unbounded) + " never failed: lower bounds)" : "") << "\n";
  std::cout << "\nratio > 1: the bound is conservative by that factor; < 1: the bound (82) is violated (a disturbance "
               "below it kept the errors out of N).\n";
  if (!a.json.empty()) out.stage(a.json, json_text(tolerance_json(r, s), pb));
  out.commit();
  if (!a.json.empty()) std::cout << "wrote " << a.json << "\n";
  return 0;
}

}  // namespace

void add_tolerance(CLI::App& app, Commands& c) {
  auto a = std::make_shared<ToleranceArgs>();
  auto* cmd = app.add_subcommand("tolerance", "the disturbance bound of eq (82) against the tolerance the closed loop shows, on every (dt, T) of the study");
  add_problem_options(cmd, a->problem, false);
  cmd->add_option("--s-max", a->s_max, "s_max of the neighbourhood N (81)")->required()->check(finite_number());
  cmd->add_option("--psi-max", a->psi_max, "Psi_max of N (81), < 1")->required()->check(finite_number());
  cmd->add_option("--random-runs", a->random_runs, "Monte Carlo runs (seeds seed, seed+1, ...)")
      ->check(integer_in(1, 1000000));
  cmd->add_option("--initial-conditions", a->initial_conditions,
                  "initial conditions a disturbance must be tolerated from (the problem's and seeded perturbations)")
      ->check(integer_in(1, 1000));
  cmd->add_flag("--strict-S", a->strict_S,
                "N around I also requires the product conditions Q_ij Q_ji <= 0 of S (58), which fail near I for "
                "rotation axes near a coordinate plane");
  cmd->add_option("--seed", a->seed, "first seed of the random disturbances (0 .. 2^63 - 1)")
      ->check(integer_in(0, 9223372036854775807LL));
  cmd->add_option("--json", a->json, "write the result as JSON");
  add_parallel_options(cmd, a->parallel, &a->threads);
  c.add(cmd, [a] { return run(*a); });
}

}  // namespace ftstune
