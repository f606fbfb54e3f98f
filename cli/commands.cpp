#include "commands.hpp"
#include "format.hpp"
#include "report.hpp"
#include "cvode_plant.hpp"
#include "analysis.hpp"
#include "falsify.hpp"
#include "tolerance.hpp"
#include "params.hpp"
#include "tuner.hpp"
#include <thread>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <iomanip>
#include <sstream>

#include "alloc_counter.hpp"
#include "ftstune_version.hpp"
#include "increments.hpp"
#include "output.hpp"
#include "problem_io.hpp"
#include "rollout.hpp"

namespace ftstune {
namespace fs = std::filesystem;

std::string source_file(const std::string& relative) {
  if (fs::exists(relative)) return relative;
  const fs::path p = fs::path(FTSTUNE_SOURCE_DIR) / relative;
  if (fs::exists(p)) return p.string();
  return relative;
}

Scheme parse_scheme(const std::string& s) {
  if (s == "discrete") return Scheme::discrete;
  if (s == "continuous") return Scheme::continuous;
  throw UsageError("--scheme must be discrete or continuous (got " + s + ")");
}

Problem load_with_overrides(const ProblemArgs& a) {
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
  return load_problem(path, sets);
}

namespace {


void ensure_dir(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw UsageError(dir + ": cannot create the output directory (" + ec.message() + ")");
}

nlohmann::json record(const Problem& pb) {
  return {{"problem", problem_json(pb)}, {"versions", versions_json()}};
}

/// Writes j plus the record of the problem and versions to path, and says so.
void write_json(const std::string& path, nlohmann::json j, const Problem& pb) {
  j.update(record(pb));
  write_text(path, j.dump(2) + "\n");
  std::cout << "wrote " << path << "\n";
}

// ---- Table 1 --------------------------------------------------------------------------

struct PaperRow {
  std::string scheme;
  double dt, tf, dV_max;
};

std::vector<PaperRow> read_table1(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw UsageError(path + ": cannot open the paper's Table 1 data");
  std::vector<PaperRow> rows;
  std::string line;
  std::getline(in, line);  // header: scheme,dt,tf,dV_max
  long lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ss(line);
    PaperRow r;
    std::string dt, tf, dv;
    if (!std::getline(ss, r.scheme, ',') || !std::getline(ss, dt, ',') || !std::getline(ss, tf, ',') ||
        !std::getline(ss, dv, ','))
      throw UsageError(path + ":" + std::to_string(lineno) + ": expected scheme,dt,tf,dV_max");
    try {
      r.dt = std::stod(dt);
      r.tf = std::stod(tf);
      r.dV_max = std::stod(dv);
    } catch (const std::exception&) {
      throw UsageError(path + ":" + std::to_string(lineno) + ": dt, tf, dV_max must be numbers");
    }
    rows.push_back(r);
  }
  return rows;
}

const PaperRow* find_paper(const std::vector<PaperRow>& t, Scheme s, double dt, double tf) {
  for (const auto& r : t)
    if (r.scheme == to_string(s) && std::fabs(r.dt - dt) < 1e-12 && std::fabs(r.tf - tf) < 1e-9) return &r;
  return nullptr;
}

/// The paper reads a ΔV_max of rounding size as "negligible (to machine precision)".
/// Its values are 1e-15..1e-25 (discrete) and 2e-5..1.8 (continuous); 1e-12 separates them.
bool paper_is_rounding(double dV) { return dV < 1e-12; }

/// The paper's sense: ΔV_max negligible against the run's V ("to machine precision").
std::string measured_class(const RunSummary& s) {
  if (s.result.status != RolloutStatus::ok) return std::string(to_string(s.result.status));
  return s.total.rounding_level_of_run() ? "rounding" : "significant";
}

}  // namespace

// ---- simulate -------------------------------------------------------------------------

nlohmann::json stats_json(const CvodeStats& st, const CvodeSettings& cv, CvodeMode mode) {
  return {{"integrator", "SUNDIALS CVODE"},
          {"mode", to_string(mode)},
          {"method", to_string(cv.method)},
          {"rtol", cv.rtol},
          {"atol", cv.atol},
          {"jacobian", "CVODE difference quotient (dense)"},
          {"steps", st.steps},
          {"rhs_evals", st.rhs_evals},
          {"error_test_failures", st.error_test_failures},
          {"nonlinear_failures", st.nonlinear_failures},
          {"restarts", st.restarts},
          {"max_orthogonality_error", st.max_orthogonality_error},
          {"final_orthogonality_error", st.final_orthogonality_error},
          {"max_quaternion_drift", st.max_quaternion_drift},
          {"stopped_at_v_stop", st.converged_early},
          {"stop_time", st.stop_time},
          {"message", st.message}};
}

int cmd_simulate(const SimulateArgs& a) {
  const Problem pb = load_with_overrides(a.problem);
  const Scheme scheme = parse_scheme(a.scheme);
  RolloutWorkspace<double> ws;
  ws.prepare(pb);
  const bool cvode = a.plant == "cvode";
  if (!cvode && !a.mode.empty()) throw UsageError("--mode needs --plant cvode");
  const CvodeMode mode = a.mode.empty() ? pb.cvode.mode
                                        : (a.mode == "continuous" ? CvodeMode::continuous : CvodeMode::sampled);
  if (cvode && mode == CvodeMode::continuous && scheme != Scheme::continuous)
    throw UsageError("--mode continuous runs the continuous scheme only: add --scheme continuous");
  CvodeStats stats;
  const RolloutResult res = cvode ? rollout_cvode(pb, scheme, mode, ws, stats) : rollout(pb, scheme, ws);
  const RunSummary s = summarize(pb, scheme, res, ws);
  ensure_dir(a.out);
  nlohmann::json j = run_json(s);
  j["plant"] = cvode ? "cvode" : "lgvi";
  if (cvode) j["solver"] = stats_json(stats, pb.cvode, mode);
  j.update(record(pb));
  write_text((fs::path(a.out) / "trajectory.csv").string(), trajectory_csv(ws, res.rows));
  write_text((fs::path(a.out) / "summary.json").string(), j.dump(2) + "\n");
  std::cout << "scheme " << to_string(scheme) << ", coupling " << to_string(pb.options.coupling)
            << ", dt " << pb.scenario.dt << " s, T " << pb.scenario.tf << " s: " << to_string(res.status);
  if (res.status != RolloutStatus::ok) std::cout << " at step " << res.step << " (" << res.message << ")";
  std::cout << "\n  final position error " << sci(s.final_position_error) << " m, attitude error "
            << sci(s.final_attitude_error) << " rad, dV_max " << sci(s.total.dV_max)
            << ", settling time "
            << (s.settling_time ? fixed(*s.settling_time) + " s" : std::string("not reached"))
            << "\n";
  if (cvode)
    std::cout << "  CVODE (" << to_string(mode) << ", " << to_string(pb.cvode.method) << ", rtol "
              << pb.cvode.rtol << "): " << stats.steps << " steps, " << stats.rhs_evals << " RHS evaluations, "
              << stats.error_test_failures << " error-test failures, " << stats.restarts
              << " restarts; max |R^T R - I| " << sci(stats.max_orthogonality_error, 1)
              << (stats.converged_early ? "; stopped at V < v_stop, t = " + fixed(stats.stop_time, 4) : "") << "\n";
  std::cout << "  wrote " << (fs::path(a.out) / "trajectory.csv").string() << " and "
            << (fs::path(a.out) / "summary.json").string() << "\n";
  if (res.status != RolloutStatus::ok) {
    std::cerr << "ftstune: " << to_string(res.status) << " at step " << res.step << ": " << res.message
              << (stats.message.empty() ? "" : ": " + stats.message) << "\n";
    return 1;
  }
  return 0;
}

// ---- tune -----------------------------------------------------------------------------

int cmd_tune(const TuneArgs& a) {
  const Problem pb = load_with_overrides(a.problem);
  if (!pb.tune.present) throw UsageError(pb.source + ": no [tune] section: nothing to tune");
  TuneSettings ts;
  ts.optimizer = a.optimizer;
  ts.threads = a.threads > 0 ? a.threads : std::max(1u, std::thread::hardware_concurrency());
  ts.opt.max_evals = a.max_evals;
  ts.opt.time_limit = a.time_limit;
  ts.opt.seed = a.seed;
  if (!a.quiet)
    ts.opt.progress = [](long evals, double best, double secs) {
      std::fprintf(stderr, "[tune] %6ld evaluations  best cost %.6e  %.1f s\n", evals, best, secs);
    };
  TuneResult r;
  try {
    r = run_tune(pb, ts);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  std::cout << "ftstune " FTSTUNE_VERSION " tune " << pb.source << " (" << to_string(pb.tune.scheme) << " scheme, "
            << r.before_scenarios.size() << " scenario" << (r.before_scenarios.size() > 1 ? "s" : "") << ", "
            << (pb.tune.worst_case ? "worst case" : "mean") << ")\n"
            << "optimizer " << a.optimizer << ": " << r.opt.status << " (" << r.opt.message << "), "
            << r.opt.evaluations << " evaluations, " << fixed(r.opt.seconds, 2) << " s, seed " << a.seed << "\n\n";
  std::printf("%-20s %14s %14s\n", "parameter", "initial", "final");
  for (size_t i = 0; i < pb.tune.parameters.size(); ++i) {
    const TuneParameter& p = pb.tune.parameters[i];
    std::printf("%-20s %14.6g %14.6g\n", p.name.c_str(), parameter_value(p, r.u0[i]), parameter_value(p, r.u[i]));
  }
  std::printf("\n%-20s %14s %14s\n", "cost term", "before", "after");
  for (int t = 0; t < kNumTerms; ++t)
    std::printf("%-20s %14.6e %14.6e\n", cost_term_name(t), r.before.terms[t], r.after.terms[t]);
  std::printf("%-20s %14.6e %14.6e\n", "total", r.before.total, r.after.total);
  if (a.optimizer.rfind("ceres", 0) == 0)
    std::printf("(Ceres minimised the least-squares form, final 0.5*sum r^2 = %.6e; the table is the tuner's cost)\n",
                r.opt.cost);
  // closed-loop figures before -> after, per scenario
  const std::vector<Problem> before = tuning_scenarios(pb), after = tuning_scenarios(r.tuned);
  std::printf("\n%-12s %-7s %10s %10s %10s %8s %7s %7s %11s\n", "scenario", "", "status", "|b_err|_T", "att_T",
              "settle", "max_f", "max_tau", "dV_max");
  for (size_t i = 0; i < before.size(); ++i) {
    for (int which = 0; which < 2; ++which) {
      const Problem& p = which == 0 ? before[i] : after[i];
      RolloutWorkspace<double> ws;
      ws.prepare(p);
      const RolloutResult res = rollout(p, pb.tune.scheme, ws);
      const RunSummary s = summarize(p, pb.tune.scheme, res, ws, pb.tune.weights.settle_tol);
      char name[64];
      std::snprintf(name, sizeof name, "dt=%g T=%g", p.scenario.dt, p.scenario.tf);
      std::printf("%-12s %-7s %10s %10s %10s %8s %7s %7s %11s\n", which == 0 ? name : "", which == 0 ? "before" : "after",
                  to_string(res.status), sci(s.final_position_error, 2).c_str(), sci(s.final_attitude_error, 2).c_str(),
                  s.settling_time ? fixed(*s.settling_time, 2).c_str() : "-", fixed(s.max_thrust, 1).c_str(),
                  fixed(s.max_torque, 2).c_str(), sci(s.total.dV_max, 2).c_str());
    }
  }
  if (!a.out.empty()) {
    Problem tuned = r.tuned;
    // K_scale is relative to the written K: rescale its bounds so the file reloads
    for (size_t i = 0; i < tuned.tune.parameters.size(); ++i) {
      TuneParameter& p = tuned.tune.parameters[i];
      if (p.name.find("K_scale") != std::string::npos) {
        const double s = parameter_value(p, r.u[i]);
        p.lower /= s;
        p.upper /= s;
      }
    }
    std::ostringstream meta;
    meta << "\n[meta]\ntuned_from = \"" << pb.source << "\"\noptimizer = \"" << a.optimizer
         << "\"\nmax_evals = " << a.max_evals << "\ntime_limit = " << a.time_limit << "\nseed = " << a.seed
         << "\nevaluations = " << r.opt.evaluations << "\nstatus = \"" << r.opt.status << "\"\nfinal_cost = "
         << std::setprecision(17) << r.after.total << "\ninitial_cost = " << r.before.total
         << "\nftstune_version = \"" FTSTUNE_VERSION "\"\n";
    write_text(a.out, problem_to_toml(tuned, {"Tuned by ftstune " FTSTUNE_VERSION " tune " + pb.source,
                                              "optimizer " + a.optimizer + ", seed " + std::to_string(a.seed)}) +
                          meta.str());
    std::cout << "\nwrote " << a.out << "\n";
  }
  if (!a.json.empty()) {
    nlohmann::json h = nlohmann::json::array();
    for (const auto& e : r.opt.history) {
      nlohmann::json params = nlohmann::json::object();
      for (size_t i = 0; i < e.x.size() && i < pb.tune.parameters.size(); ++i)
        params[pb.tune.parameters[i].name] = parameter_value(pb.tune.parameters[i], e.x[i]);
      h.push_back({{"evaluation", e.evaluation}, {"cost", e.cost}, {"parameters", params}});
    }
    write_json(a.json,
               {{"optimizer", a.optimizer}, {"seed", a.seed}, {"status", r.opt.status},
                {"evaluations", r.opt.evaluations}, {"initial_cost", r.before.total},
                {"final_cost", r.after.total}, {"history", h}},
               pb);
  }
  return r.opt.usable ? 0 : 1;
}

// ---- verify ---------------------------------------------------------------------------

nlohmann::json verify_json(const VerifyRun& v) {
  const IncrementStats& t = v.components[0].inc;
  auto find = [&](const char* n) -> const IncrementStats& {
    for (const auto& c : v.components)
      if (c.name == n) return c.inc;
    return t;
  };
  nlohmann::json comps = nlohmann::json::array();
  for (const auto& c : v.components) {
    nlohmann::json r = c.rate.available ? nlohmann::json{{"alpha", c.rate.alpha}, {"gamma_min", c.rate.gamma_min},
                                                          {"steps", c.rate.steps_used}}
                                        : nlohmann::json(nullptr);
    comps.push_back({{"name", c.name}, {"dV_max", c.inc.dV_max}, {"argmax_step", c.inc.argmax_step},
                     {"positive", c.inc.positive}, {"significant", c.inc.significant},
                     {"worst_relative", c.worst_relative}, {"decrease_rate", r}});
  }
  const ConvergenceAnalysis& c = v.convergence;
  return {{"scheme", to_string(v.scheme)},
          {"plant", v.plant},
          {"coupling", to_string(v.coupling)},
          {"dt", v.dt},
          {"tf", v.tf},
          {"status", to_string(v.result.status)},
          {"dV_max", t.dV_max},
          {"dV_max_pos", find("V_pos").dV_max},
          {"dV_max_att", find("V_att").dV_max},
          {"dV_max_l", find("V_l").dV_max},
          {"dV_argmax_step", t.argmax_step},
          {"positive_increments", t.positive},
          {"significant_positive_increments", t.significant},
          {"settling_step", c.settle_step_position ? nlohmann::json(*c.settle_step_position) : nlohmann::json(nullptr)},
          {"attitude_settling_step", c.settle_step_attitude ? nlohmann::json(*c.settle_step_attitude) : nlohmann::json(nullptr)},
          {"final_position_error", c.final_position_error},
          {"final_attitude_error", c.final_attitude_error},
          {"stalled", c.stalled},
          {"tail_decay", c.tail_decay},
          {"verdict", v.verdict},
          {"components", comps}};
}

int cmd_verify(const VerifyArgs& a) {
  const Problem base = load_with_overrides(a.problem);
  const std::vector<StudyRun> study = run_study(base, true);
  const std::vector<VerifiedRun> verified = verify_study(study, a.cvode, a.quiet);
  nlohmann::json runs = nlohmann::json::array();
  std::printf("%-10s %-6s %-14s %5s %5s %-12s %10s %6s %6s %6s %6s %9s %7s %9s %9s %s\n", "scheme", "plant", "coupling",
              "dt", "T", "status", "dV_max", "at_k", "pos", "signif", "alpha", "gamma_min", "settle", "|b_err|_T",
              "att_T", "stall");
  std::vector<std::string> verdicts;
  for (const VerifiedRun& vr : verified) {
    const VerifyRun& v = vr.verify;
    const RolloutResult& res = vr.res;
    const auto& t = v.components[0];
    std::printf("%-10s %-6s %-14s %5g %5g %-12s %10s %6ld %6ld %6ld %6s %9s %7s %9s %9s %s\n", to_string(v.scheme),
                vr.plant.c_str(), to_string(v.coupling), v.dt, v.tf,
                (std::string(to_string(res.status)) + (res.status != RolloutStatus::ok ? "@" + std::to_string(res.step) : "")).c_str(),
                sci(t.inc.dV_max, 2).c_str(), t.inc.argmax_step, t.inc.positive, t.inc.significant,
                t.rate.available ? fixed(t.rate.alpha, 2).c_str() : "-",
                t.rate.available ? sci(t.rate.gamma_min, 1).c_str() : "-",
                v.convergence.settle_step_position ? std::to_string(*v.convergence.settle_step_position).c_str() : "-",
                sci(v.convergence.final_position_error, 1).c_str(), sci(v.convergence.final_attitude_error, 1).c_str(),
                v.convergence.stalled ? "yes" : "no");
    char line[400];
    std::snprintf(line, sizeof line, "  %s/%s/%s dt=%g: %s", to_string(v.scheme), vr.plant.c_str(), to_string(v.coupling),
                  v.dt, v.verdict.c_str());
    verdicts.push_back(line);
    runs.push_back(verify_json(v));
  }
  std::cout << "\nVerdicts (V = V_pos (35) + V_att (66), eq 97; 'significant' = above " << IncrementStats::kRoundingFactor
            << " eps max(|V_k|, |V_k+1|); alpha, gamma_min: fitted V_{k+1} - V_k <= -gamma V_k^alpha, Lemma 3.1):\n";
  for (const auto& v : verdicts) std::cout << v << "\n";
  std::cout << "These are the worst cases found along these rollouts, not proofs.\n";
  if (!a.json.empty()) {
    write_json(a.json, {{"runs", runs}}, base);
  }
  return 0;
}

// ---- tolerance ------------------------------------------------------------------------

int cmd_tolerance(const ToleranceArgs& a) {
  const Problem pb = load_with_overrides(a.problem);
  ToleranceSettings s;
  s.s_max = a.s_max;
  s.psi_max = a.psi_max;
  s.random_runs = a.random_runs;
  s.seed = a.seed;
  s.threads = a.threads > 0 ? a.threads : std::max(1u, std::thread::hardware_concurrency());
  ToleranceResult r;
  try {
    r = measure_tolerance(pb, s);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  const NeighbourhoodCheck& n = r.neighbourhood;
  std::cout << "ftstune " FTSTUNE_VERSION " tolerance " << pb.source << " (discrete scheme, kl = " << pb.discrete.kl
            << ", dt = " << pb.scenario.dt << ", p = " << pb.discrete.p << ")\n"
            << "N (81): |s_K| <= " << s.s_max << ", |psi| <= " << s.psi_max << " (Psi_max < 1: yes)\n"
            << "  rays from I leaving {|s_K| <= s_max} before theta = pi: " << n.exits_before_pi << " of " << n.directions
            << (n.well_defined() ? " (a neighbourhood of I alone: well defined)" : " (it reaches another critical point: NOT well defined)")
            << "\n  rays staying inside S (58) until then: " << n.stay_in_S << " of " << n.directions
            << (n.inside_S() ? "" : " (N is not inside S x R^3 as Corollary 6.1 assumes)") << "\n"
            << "bound (82): |uD| <= " << sci(r.bound.bound_impulse) << " N m s (torque impulse), i.e. |tau_D| <= "
            << sci(r.bound.bound_torque) << " N m\n"
            << "undisturbed closed loop enters N by " << s.enter_by * 100 << "% of T and stays: "
            << (r.undisturbed_enters ? "yes" : "NO") << "\n\n";
  std::printf("%-11s %6s %16s %12s  %s\n", "class", "cases", "empirical |tau|", "ratio", "worst case");
  nlohmann::json classes = nlohmann::json::object();
  for (const auto& c : r.classes) {
    const double ratio = c.empirical_torque / r.bound.bound_torque;
    std::printf("%-11s %6d %16s %12s  %s\n", c.name.c_str(), c.cases, sci(c.empirical_torque, 3).c_str(),
                sci(ratio, 2).c_str(), c.worst.c_str());
    classes[c.name] = {{"empirical_torque", c.empirical_torque}, {"ratio", ratio}, {"worst", c.worst}, {"cases", c.cases}};
  }
  std::cout << "\nratio = empirical / bound: > 1 the bound is conservative by that factor; < 1 the bound (82) is violated "
               "(a disturbance below it kept the errors out of N).\n";
  if (!a.json.empty()) {
    nlohmann::json out = {{"bound_impulse", r.bound.bound_impulse},
                          {"bound_torque", r.bound.bound_torque},
                          {"s_max", s.s_max},
                          {"psi_max", s.psi_max},
                          {"neighbourhood", {{"directions", n.directions}, {"exits_before_pi", n.exits_before_pi},
                                             {"stay_in_S", n.stay_in_S}, {"well_defined", n.well_defined()}}},
                          {"undisturbed_enters", r.undisturbed_enters},
                          {"empirical_torque", classes},
                          {"ratio", r.classes.empty() ? 0.0 : r.classes[0].empirical_torque / r.bound.bound_torque},
                          {"seed", s.seed},
                          {"random_runs", s.random_runs}};
    write_json(a.json, out, pb);
  }
  return 0;
}

// ---- falsify --------------------------------------------------------------------------

int cmd_falsify(const FalsifyArgs& a) {
  const Problem pb = load_with_overrides(a.problem);
  FalsifySettings s;
  s.scheme = parse_scheme(a.scheme);
  s.objective = a.objective == "final_error"     ? FalsifyObjective::final_error
                : a.objective == "settling_time" ? FalsifyObjective::settling_time
                                                 : FalsifyObjective::dV_max;
  if (a.optimizer.rfind("nlopt:", 0) != 0) throw UsageError("--optimizer must be nlopt:NAME (got " + a.optimizer + ")");
  s.optimizer = a.optimizer.substr(6);
  s.budget = a.budget;
  s.seed = a.seed;
  if (a.rotation_center.size() == 3) s.box.rotation_center = Vec3d(a.rotation_center[0], a.rotation_center[1], a.rotation_center[2]);
  s.box.rotation_max = a.rotation_max;
  s.box.omega_max = a.omega_max;
  s.box.position_max = a.position_max;
  s.box.velocity_max = a.velocity_max;
  s.box.torque_max = a.torque_max;
  for (double m : {a.rotation_max, a.omega_max, a.position_max, a.velocity_max})
    if (!(m >= 0)) throw UsageError("box half-widths must be >= 0");
  FalsifyResult r;
  try {
    r = falsify(pb, s);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  auto show = [&](const char* who, const FalsifyCase& c) {
    const Problem& p = c.problem;
    std::cout << who << ": " << a.objective << " = " << sci(c.objective) << " (" << c.status << ")\n"
              << "    rotation vector " << Vec3d(c.x[0], c.x[1], c.x[2]).transpose() << " (angle "
              << fixed(Vec3d(c.x[0], c.x[1], c.x[2]).norm(), 3) << " rad), Omega0 " << p.scenario.Omega0.transpose()
              << "\n    b0 - b_d(0) " << Vec3d(c.x[6], c.x[7], c.x[8]).transpose() << ", v0 - v_d(0) "
              << Vec3d(c.x[9], c.x[10], c.x[11]).transpose();
    if (c.x.size() == 15) std::cout << ", torque " << Vec3d(c.x[12], c.x[13], c.x[14]).transpose();
    std::cout << "\n";
  };
  std::cout << "ftstune " FTSTUNE_VERSION " falsify " << pb.source << ": maximise " << a.objective << " ("
            << to_string(s.scheme) << " scheme), " << a.optimizer << " + " << s.local << " polish ("
            << r.optimizer_status << "), " << r.search_evaluations << " rollouts each, seed " << a.seed << "\n";
  show("worst case found by the search", r.search);
  show("worst case found by random sampling (baseline)", r.random);
  std::cout << (r.search.objective > r.random.objective ? "the search beat random sampling"
                                                        : "random sampling did as well or better (the search did not beat the baseline)")
            << "\nThe worst case found, not a proof of the worst case.\n";
  if (!a.out.empty()) {
    write_text(a.out, problem_to_toml(r.search.problem,
                                      {"Worst case found by ftstune " FTSTUNE_VERSION " falsify " + pb.source,
                                       "objective " + a.objective + " = " + sci(r.search.objective, 10) + ", scheme " +
                                           to_string(s.scheme) + ", optimizer " + a.optimizer + ", budget " +
                                           std::to_string(a.budget) + ", seed " + std::to_string(a.seed),
                                       "replay: ftstune simulate THIS_FILE --scheme " + std::string(to_string(s.scheme)) +
                                           " --out DIR"}));
    std::cout << "wrote " << a.out << "\n";
  }
  return 0;
}

// ---- gap ------------------------------------------------------------------------------

int cmd_gap(const GapArgs& a) {
  const Problem base = load_with_overrides(a.problem);
  nlohmann::json rows = nlohmann::json::array();
  std::printf("%-10s %5s %5s | %-9s %10s %10s %11s | %-9s %10s %10s %11s | %10s %10s %10s | %8s %9s\n", "scheme", "dt",
              "T", "LGVI", "|b_err|_T", "att_T", "dV_max", "CVODE", "|b_err|_T", "att_T", "dV_max", "max|db|",
              "max|dR|", "max|dW|", "steps", "rhs");
  int failures = 0;
  for (Scheme scheme : {Scheme::discrete, Scheme::continuous}) {
    for (const StudyCase& c : base.scenario.study) {
      Problem pb = base;
      pb.scenario.dt = c.dt;
      pb.scenario.tf = c.tf;
      RolloutWorkspace<double> wl, wc;
      wl.prepare(pb);
      wc.prepare(pb);
      const RolloutResult rl = rollout(pb, scheme, wl);
      CvodeStats st;
      const auto t0 = std::chrono::steady_clock::now();
      const RolloutResult rc = rollout_cvode(pb, scheme, CvodeMode::sampled, wc, st);
      const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (rc.status != RolloutStatus::ok && !st.message.empty()) ++failures;
      const RunSummary sl = summarize(pb, scheme, rl, wl), sc = summarize(pb, scheme, rc, wc);
      const TrajectoryDifference diff = compare_trajectories(wl, rl.rows, wc, rc.rows);
      const double db = diff.position, dR = diff.attitude, dW = diff.angular_velocity;
      auto status = [](const RunSummary& s) {
        std::string x = to_string(s.result.status);
        if (s.result.status != RolloutStatus::ok) x += "@" + std::to_string(s.result.step);
        return x;
      };
      std::printf("%-10s %5g %5g | %-9s %10s %10s %11s | %-9s %10s %10s %11s | %10s %10s %10s | %8ld %9ld\n",
                  to_string(scheme), c.dt, c.tf, status(sl).c_str(), sci(sl.final_position_error, 2).c_str(),
                  sci(sl.final_attitude_error, 2).c_str(), sci(sl.total.dV_max, 3).c_str(), status(sc).c_str(),
                  sci(sc.final_position_error, 2).c_str(), sci(sc.final_attitude_error, 2).c_str(),
                  sci(sc.total.dV_max, 3).c_str(), sci(db, 2).c_str(), sci(dR, 2).c_str(), sci(dW, 2).c_str(),
                  st.steps, st.rhs_evals);
      if (!a.quiet) std::fprintf(stderr, "  [%s dt=%g: CVODE %.3f s]\n", to_string(scheme), c.dt, secs);
      nlohmann::json lg = run_json(sl), cv = run_json(sc);
      cv["solver"] = stats_json(st, pb.cvode, CvodeMode::sampled);
      rows.push_back({{"scheme", to_string(scheme)},
                      {"coupling", to_string(pb.options.coupling)},
                      {"dt", c.dt},
                      {"tf", c.tf},
                      {"lgvi", lg},
                      {"cvode", cv},
                      {"max_position_difference", db},
                      {"max_attitude_difference", dR},
                      {"max_angular_velocity_difference", dW},
                      {"compared_rows", diff.rows}});
    }
  }
  std::cout << "max|db| (m), max|dR| (rad, |log(R_lgvi^T R_cvode)|), max|dW| (rad/s): largest differences between "
               "the LGVI model and the CVODE plant over the rows both runs reached.\n";
  if (!a.json.empty()) {
    write_json(a.json, {{"runs", rows}}, base);
  }
  return failures ? 1 : 0;
}

// ---- reproduce ------------------------------------------------------------------------

std::string study_text(const Problem& base, const std::vector<StudyRun>& study) {
  const std::string table_path = source_file("data/table1.csv");
  const std::vector<PaperRow> table1 = read_table1(table_path);
  std::ostringstream os;
  char line[512];
  os << "ftstune " FTSTUNE_VERSION " reproduce: " << base.source << "\n"
     << "p = " << base.discrete.p << ", K = diag(" << base.discrete.K.transpose() << "), kp = " << base.discrete.kp
     << ", kl = " << base.discrete.kl << ", thrust " << to_string(base.options.thrust) << ", desired attitude "
     << to_string(base.options.desired_attitude) << ", continuous torque " << to_string(base.options.continuous_torque)
     << ", desired rates " << to_string(base.options.desired_rates) << "\n"
     << "dV_max (eq 97): max positive V_{k+1} - V_k, V = V_pos (35) + V_att (66).\n"
     << "dV/Vmax: dV_max over the run's largest V; the paper's 'machine precision' reading is dV/Vmax <= "
     << IncrementStats::kRoundingFactor << " eps = " << sci(IncrementStats::kRoundingFactor * 2.220446049250313e-16, 1)
     << ".\nsignif: increments above " << IncrementStats::kRoundingFactor
     << " eps max(|V_k|, |V_k+1|), i.e. significant against V at their own step.\n\n";
  std::snprintf(line, sizeof line, "%-10s %-14s %5s %5s %-9s %11s %11s %9s %11s %11s %11s %6s %10s %10s %7s %7s %7s\n",
                "scheme", "coupling", "dt", "T", "status", "dV_max", "paper", "dV/Vmax", "dV_pos", "dV_att", "dV_l",
                "signif", "|b_err|_T", "att_err_T", "settle", "max_f", "max_tau");
  os << line;
  for (const StudyRun& r : study) {
    const RunSummary& s = r.summary;
    const PaperRow* p = find_paper(table1, s.scheme, s.dt, s.tf);
    std::string status = to_string(s.result.status);
    if (s.result.status != RolloutStatus::ok) status += "@" + std::to_string(s.result.step);
    std::snprintf(line, sizeof line, "%-10s %-14s %5g %5g %-9s %11s %11s %9s %11s %11s %11s %6ld %10s %10s %7s %7s %7s\n",
                  to_string(s.scheme), to_string(s.coupling), s.dt, s.tf, status.c_str(), sci(s.total.dV_max).c_str(),
                  p ? sci(p->dV_max).c_str() : "-",
                  sci(s.total.V_max > 0 ? s.total.dV_max / s.total.V_max : 0.0, 1).c_str(), sci(s.pos.dV_max).c_str(),
                  sci(s.att.dV_max).c_str(), sci(s.l.dV_max).c_str(), s.total.significant,
                  sci(s.final_position_error, 2).c_str(), sci(s.final_attitude_error, 2).c_str(),
                  s.settling_time ? fixed(*s.settling_time, 2).c_str() : "-", fixed(s.max_thrust, 1).c_str(),
                  fixed(s.max_torque, 2).c_str());
    os << line;
  }
  os << "\nAgainst the paper's Table 1 (" << table_path << "):\n";
  int agree = 0, disagree = 0;
  for (const StudyRun& r : study) {
    const RunSummary& s = r.summary;
    const PaperRow* p = find_paper(table1, s.scheme, s.dt, s.tf);
    if (!p) continue;
    const std::string paper = paper_is_rounding(p->dV_max) ? "rounding" : "significant";
    const std::string ours = measured_class(s);
    const bool same = paper == ours;
    (same ? agree : disagree)++;
    os << "  " << (same ? "AGREES   " : "DISAGREES") << "  " << to_string(s.scheme) << ", " << to_string(s.coupling)
       << ", dt " << s.dt << ": paper dV_max " << sci(p->dV_max) << " (" << paper << "), measured "
       << sci(s.total.dV_max) << " (" << ours;
    if (ours == "significant" && paper == "significant") os << ", " << sci(s.total.dV_max / p->dV_max, 1) << " times the paper's";
    if (s.result.status != RolloutStatus::ok) os << " at step " << s.result.step << ": " << s.result.message;
    os << ")";
    if (s.result.status == RolloutStatus::ok && ours == "significant")
      os << "; the largest increments come from " << (s.pos.dV_max > s.att.dV_max ? "V_pos" : "V_att");
    if (s.result.status == RolloutStatus::ok) {
      if (s.settling_time)
        os << "; tracks (|b_err| < " << s.settle_tol << " m from t = " << fixed(*s.settling_time, 2) << " s)";
      else
        os << "; does NOT track within T (|b_err|_T = " << sci(s.final_position_error, 2) << " m, attitude error "
           << sci(s.final_attitude_error, 2) << " rad)";
    }
    if (s.result.status == RolloutStatus::ok && ours == "rounding" && s.total.significant > 0)
      os << "; but " << s.total.significant << " increments are significant against V at their own step (V has become tiny)";
    os << "\n";
  }
  os << "  " << agree << " of " << (agree + disagree)
     << " runs agree with the paper's reading (rounding level for the discrete scheme, significant for the sampled "
        "continuous one).\n";
  for (Coupling coupling : {Coupling::underactuated, Coupling::fully_actuated}) {
    std::vector<const RunSummary*> cont;
    for (const StudyRun& r : study)
      if (r.summary.scheme == Scheme::continuous && r.summary.coupling == coupling) cont.push_back(&r.summary);
    std::sort(cont.begin(), cont.end(), [](auto* x, auto* y) { return x->dt < y->dt; });
    bool grows = cont.size() > 1;
    for (size_t i = 1; i < cont.size(); ++i)
      grows = grows && cont[i]->total.dV_max > cont[i - 1]->total.dV_max && cont[i]->result.status == RolloutStatus::ok;
    os << "  Continuous scheme, " << to_string(coupling) << ": dV_max "
       << (grows ? "grows with dt, as in Table 1" : "does NOT grow monotonically with dt (Table 1 says it does)") << ".\n";
  }
  return os.str();
}

nlohmann::json study_json(const std::vector<StudyRun>& study) {
  const std::string table_path = source_file("data/table1.csv");
  const std::vector<PaperRow> table1 = read_table1(table_path);
  nlohmann::json runs_json = nlohmann::json::array();
  for (const StudyRun& r : study) {
    nlohmann::json j = run_json(r.summary);
    const PaperRow* p = find_paper(table1, r.summary.scheme, r.summary.dt, r.summary.tf);
    j["paper_dV_max"] = p ? nlohmann::json(p->dV_max) : nlohmann::json(nullptr);
    j["significant_positive_increments"] = r.summary.total.significant;
    runs_json.push_back(j);
  }
  return {{"runs", runs_json}, {"table1", table_path}};
}

int cmd_reproduce(const ReproduceArgs& a) {
  const Problem base = load_with_overrides(a.problem);
  const std::vector<StudyRun> study = run_study(base, a.quiet);
  const std::string text = study_text(base, study);
  std::cout << text;
  if (!a.json.empty()) {
    write_json(a.json, study_json(study), base);
  }
  if (!a.out.empty()) {
    ensure_dir(a.out);
    for (const StudyRun& r : study) {
      char name[128];
      std::snprintf(name, sizeof name, "%s_%s_dt%g_T%g", to_string(r.scheme), to_string(r.pb.options.coupling),
                    r.pb.scenario.dt, r.pb.scenario.tf);
      const fs::path dir = fs::path(a.out) / "runs" / name;
      ensure_dir(dir.string());
      nlohmann::json j = run_json(r.summary);
      j.update(record(r.pb));
      write_text((dir / "trajectory.csv").string(), trajectory_csv(r.ws, r.res.rows));
      write_text((dir / "summary.json").string(), j.dump(2) + "\n");
    }
    std::cout << "wrote each run's trajectory.csv and summary.json under " << (fs::path(a.out) / "runs").string() << "\n";
    write_report(base, study, text, a.out, a.quiet);
  }
  return 0;
}

int cmd_report(const ReportArgs& a) {
  const Problem base = load_with_overrides(a.problem);
  const std::vector<StudyRun> study = run_study(base, a.quiet);
  write_report(base, study, study_text(base, study), a.out, a.quiet);
  return 0;
}

// ---- bench ----------------------------------------------------------------------------

int cmd_bench(const BenchArgs& a) {
  const Problem pb = load_with_overrides(a.problem);
  const Scheme scheme = parse_scheme(a.scheme);
  RolloutWorkspace<double> ws;
  ws.prepare(pb);
  RolloutResult res;
  if (a.cost) {
    if (!pb.tune.present) throw UsageError(pb.source + ": --cost needs a [tune] section");
    const std::vector<double> u = initial_variables(pb);
    std::cout << "problem " << pb.source << ": tuning cost over " << tuning_scenarios(pb).size() << " scenario(s)\n";
    double rate[3] = {0, 0, 0};
    for (int threads : {1, 2}) {
      CostEvaluator ev(pb, threads);
      for (int i = 0; i < 3; ++i) ev.evaluate(u);
      const int n = std::max(10, a.repeats / 4);
      const auto t0 = std::chrono::steady_clock::now();
      for (int i = 0; i < n; ++i) ev.evaluate(u);
      rate[threads] = n / std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::cout << "  " << threads << " thread(s): " << fixed(rate[threads], 1) << " cost evaluations/s\n";
    }
    double c = 0;
    std::vector<double> g;
    auto time_of = [&](bool jet) {
      const auto t0 = std::chrono::steady_clock::now();
      for (int i = 0; i < 5; ++i) jet ? least_squares_cost_gradient(pb, u, c, g) : least_squares_cost(pb, u, c);
      return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / 5;
    };
    const double td = time_of(false), tj = time_of(true);
    std::cout << "  least-squares residuals: double " << fixed(1e3 * td, 2) << " ms, Jet<double,4> with the Jacobian of "
              << u.size() << " parameters " << fixed(1e3 * tj, 2) << " ms (" << fixed(tj / td, 1) << "x)\n";
    char line[160];
    std::snprintf(line, sizeof line, "cost_evals_per_s_1t=%.1f cost_evals_per_s_2t=%.1f jet_over_double=%.1f", rate[1],
                  rate[2], tj / td);
    std::cout << line << "\n";
    return 0;
  }
  if (a.plant == "cvode") {
    CvodeStats st;
    std::vector<double> ms;
    for (int i = 0; i < std::min(a.repeats, 20) + 2; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      res = rollout_cvode(pb, scheme, CvodeMode::sampled, ws, st);
      const auto t1 = std::chrono::steady_clock::now();
      if (i >= 2) ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    }
    std::sort(ms.begin(), ms.end());
    const double median = ms[ms.size() / 2];
    std::cout << "problem " << pb.source << ", scheme " << to_string(scheme) << ", CVODE sampled-data ("
              << to_string(pb.cvode.method) << ", rtol " << pb.cvode.rtol << "), dt " << pb.scenario.dt << ", T "
              << pb.scenario.tf << ", status " << to_string(res.status) << "\n"
              << ms.size() << " timed runs after 2 warm-up runs: median " << fixed(median, 2) << " ms, min "
              << fixed(ms.front(), 2) << " ms\n";
    char line[200];
    std::snprintf(line, sizeof line, "cvode_run_ms=%.2f steps=%ld rhs_evals=%ld restarts=%ld", median, st.steps,
                  st.rhs_evals, st.restarts);
    std::cout << line << "\n";
    return res.status == RolloutStatus::ok ? 0 : 1;
  }
  for (int i = 0; i < 5; ++i) res = rollout(pb, scheme, ws);
  std::vector<double> us;
  us.reserve(static_cast<size_t>(a.repeats));
  const std::uint64_t alloc0 = heap_allocations();
  for (int i = 0; i < a.repeats; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    res = rollout(pb, scheme, ws);
    const auto t1 = std::chrono::steady_clock::now();
    us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
  }
  const std::uint64_t allocs = heap_allocations() - alloc0;
  std::sort(us.begin(), us.end());
  const double median = us[us.size() / 2];
  const long steps = std::max<long>(1, res.rows);
  const double per_step_allocs = static_cast<double>(allocs) / (static_cast<double>(a.repeats) * steps);
  std::cout << "problem " << pb.source << ", scheme " << to_string(scheme) << ", "
            << to_string(pb.options.desired_attitude) << " desired attitude, " << ws.steps
            << " steps, status " << to_string(res.status) << "\n"
            << a.repeats << " timed rollouts after 5 warm-up runs: median " << fixed(median, 1)
            << " us, min " << fixed(us.front(), 1) << " us, max " << fixed(us.back(), 1) << " us\n"
            << "heap allocations inside the timed rollouts: " << allocs << "\n";
  char line[160];
  std::snprintf(line, sizeof line, "rollout_us=%.1f step_ns=%.1f allocations_per_step=%g", median,
                1000.0 * median / steps, per_step_allocs);
  std::cout << line << "\n";
  return 0;
}

}  // namespace ftstune
