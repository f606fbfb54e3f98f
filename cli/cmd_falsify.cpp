// ftstune falsify: worst-case search over initial conditions (and a constant torque)
// against random sampling with the same budget; the worst case as a problem file.
#include <cmath>
#include <iostream>
#include <memory>

#include "cli/command.hpp"
#include "cli/format.hpp"
#include "cli/output.hpp"
#include "cli/outputs.hpp"
#include "cli/parallel.hpp"
#include "cli/results.hpp"
#include "ftstune_version.hpp"
#include "src/problem_io.hpp"
#include "verify/falsify.hpp"

namespace ftstune {
namespace {

struct FalsifyArgs : FalsifyRequest {
  ProblemArgs problem;
  std::string out;
  ParallelOptions parallel;
};

void show(const char* who, const FalsifyCase& c, const std::string& objective) {
  const Problem& p = c.problem;
  std::cout << who << ": " << objective << " = " << sci(c.objective) << " (" << c.status << ")\n"
            << "    rotation vector " << Vec3d(c.x[0], c.x[1], c.x[2]).transpose() << " (angle "
            << fixed(Vec3d(c.x[0], c.x[1], c.x[2]).norm(), 3) << " rad), Omega0 " << p.scenario.Omega0.transpose()
            << "\n    b0 - b_d(0) " << Vec3d(c.x[6], c.x[7], c.x[8]).transpose() << ", v0 - v_d(0) "
            << Vec3d(c.x[9], c.x[10], c.x[11]).transpose();
  if (c.x.size() == 15) std::cout << ", torque " << Vec3d(c.x[12], c.x[13], c.x[14]).transpose();
  std::cout << "\n";
}

int run(const FalsifyArgs& a) {
  Outputs out("falsify");
  const ProblemFile pf = load_problem_file(a.problem);
  const Problem& pb = pf.problem;
  const FalsifySettings s = falsify_settings(a);
  // threads, or MPI ranks under mpirun: every process computes, the writer (rank 0) prints and writes
  const std::unique_ptr<exec::Executor> ex = make_executor(a.parallel);
  collective_check(*ex, [&] { out.file(a.out); });
  if (mpi_active() && ex->is_writer()) std::cerr << "ftstune falsify: " << ex->describe() << "\n";
  FalsifyResult r;
  r = falsify(pb, s, *ex);
  if (!ex->is_writer()) return 0;
  std::cout << "ftstune " FTSTUNE_VERSION " falsify " << pb.source << ": maximise " << a.objective << " ("
            << to_string(s.scheme) << " scheme), " << a.optimizer << " + " << s.local << " polish ("
            << r.optimizer_status << "), " << r.search_evaluations << " rollouts"
            << (r.random_evaluations == r.search_evaluations ? std::string(" each")
                                                              : " (random baseline " + std::to_string(r.random_evaluations) + ")")
            << ", seed " << a.seed << "\n";
  show("worst case found by the search", r.search, a.objective);
  show("worst case found by random sampling (baseline)", r.random, a.objective);
  std::cout << (r.search.objective > r.random.objective
                    ? "the search beat random sampling"
                    : "random sampling did as well or better (the search did not beat the baseline)")
            << "\nThe worst case found, not a proof of the worst case.\n";
  if (!a.out.empty()) out.stage(a.out, worst_case_toml(pb, r, a));
  out.commit();
  if (!a.out.empty()) std::cout << "wrote " << a.out << "\n";
  return 0;
}

}  // namespace

void add_falsify(CLI::App& app, Commands& c) {
  auto a = std::make_shared<FalsifyArgs>();
  auto* cmd = app.add_subcommand("falsify", "worst-case search over initial conditions and a constant torque");
  add_problem_options(cmd, a->problem, false);
  cmd->add_option("--scheme", a->scheme, "discrete | continuous")->check(CLI::IsMember(enum_choices<Scheme>()));
  cmd->add_option("--objective", a->objective, "dV_max | final_error | settling_time")
      ->check(CLI::IsMember(enum_choices<FalsifyObjective>()));
  cmd->add_option("--optimizer", a->optimizer, "nlopt:GN_... global algorithm (then an LN_BOBYQA polish)");
  cmd->add_option("--budget", a->budget, "rollouts in all (the random baseline gets the same)")
      ->check(integer_in(1, 1000000000));
  cmd->add_option("--seed", a->seed, "seed of the search and of the baseline (0 .. 2^63 - 1)")
      ->check(integer_in(0, 9223372036854775807LL));
  cmd->add_option("--rotation-center", a->rotation_center, "centre of the rotation-vector box (3 numbers)")
      ->expected(3)
      ->check(finite_number());
  cmd->add_option("--rotation-max", a->rotation_max, "half-width of the rotation-vector box (rad)")->check(finite_at_least(0));
  cmd->add_option("--omega-max", a->omega_max, "initial angular velocity box (rad/s)")->check(finite_at_least(0));
  cmd->add_option("--position-max", a->position_max, "initial position error box (m)")->check(finite_at_least(0));
  cmd->add_option("--velocity-max", a->velocity_max, "initial velocity error box (m/s)")->check(finite_at_least(0));
  cmd->add_option("--torque-max", a->torque_max, "constant torque disturbance box (N m; 0: not searched)")
      ->check(finite_at_least(0));
  cmd->add_option("--out", a->out, "write the worst case as a problem file that simulate replays");
  add_parallel_options(cmd, a->parallel);
  c.add(cmd, [a] { return run(*a); });
}

}  // namespace ftstune
