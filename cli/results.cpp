#include "cli/results.hpp"

#include <chrono>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "certify/certify.hpp"
#include "cli/command.hpp"
#include "cli/format.hpp"
#include "cli/output.hpp"
#include "cli/paper_table.hpp"
#include "ftstune_version.hpp"
#include "src/interrupt.hpp"
#include "src/problem_io.hpp"
#include "src/thread_pool.hpp"
#include "tuning/params.hpp"

namespace ftstune {

void run_simulation(const Problem& pb, const std::string& scheme, const std::string& plant, const std::string& mode,
                    SimulationRun& r, bool with_record) {
  run_rollout(pb, scheme, plant, mode, r);
  summarize_simulation(pb, r, with_record);
}

void run_rollout(const Problem& pb, const std::string& scheme, const std::string& plant, const std::string& mode,
                 SimulationRun& r) {
  r.stats = CvodeStats{};
  if (!from_string(scheme, r.scheme))
    throw UsageError("--scheme: must be one of " + choices_text<Scheme>() + " (got " + scheme + ")");
  if (plant != "lgvi" && plant != "cvode") throw UsageError("--plant: must be one of lgvi | cvode (got " + plant + ")");
  r.cvode = plant == "cvode";
  if (!r.cvode && !mode.empty()) throw UsageError("--mode needs --plant cvode");
  r.mode = pb.cvode.mode;
  if (!mode.empty() && !from_string(mode, r.mode))
    throw UsageError("--mode: must be one of " + choices_text<CvodeMode>() + " (got " + mode + ")");
  if (r.cvode && r.mode == CvodeMode::continuous && r.scheme != Scheme::continuous)
    throw UsageError("--mode continuous runs the continuous scheme only: add --scheme continuous");
  if (!r.ws.fits(pb)) r.ws.prepare(pb);
  r.res = r.cvode ? rollout_cvode(pb, r.scheme, r.mode, r.ws, r.stats) : rollout(pb, r.scheme, r.ws);
}

void summarize_simulation(const Problem& pb, SimulationRun& r, bool with_record) {
  r.summary = summarize(pb, r.scheme, r.res, r.ws, 1e-3, r.cvode ? StateSource::integrated : StateSource::lgvi);
  r.json = run_json(r.summary);
  r.json["plant"] = r.cvode ? "cvode" : "lgvi";
  if (r.cvode) r.json["solver"] = cvode_stats_json(r.stats, pb.cvode, r.mode);
  if (with_record) r.json.update(record_json(pb));
}

nlohmann::json study_json(const std::vector<StudyRollout>& study) {
  const std::string table_path = source_file("data/table1.csv");
  const std::vector<PaperRow> table1 = read_table1(table_path);
  nlohmann::json runs_json = nlohmann::json::array();
  for (const StudyRollout& r : study) {
    nlohmann::json j = run_json(r.summary);
    const PaperRow* p = find_paper_row(table1, r.summary.scheme, r.summary.dt, r.summary.tf);
    j["paper_dV_max"] = p ? nlohmann::json(p->dV_max) : nlohmann::json(nullptr);
    j["significant_positive_increments"] = r.summary.total.significant;
    runs_json.push_back(j);
  }
  return {{"runs", runs_json}, {"table1", table_path}};
}

namespace {
nlohmann::json optional_json(const std::optional<long>& x) { return x ? nlohmann::json(*x) : nlohmann::json(nullptr); }
}  // namespace

namespace {
nlohmann::json lemma_json(const ComponentAnalysis& c) {
  const LemmaCheck& l = c.lemma;
  const DecreaseRate& f = c.fitted;
  return {{"alpha", l.alpha},
          {"alpha_source", l.alpha_source},
          {"gamma_min", l.available ? nlohmann::json(l.gamma_min) : nlohmann::json(nullptr)},
          {"gamma_min_step", l.gamma_min_step},
          {"holds", l.holds},
          {"steps", l.steps_used},
          {"violations", l.violations},
          {"violation_steps", l.violation_steps},
          {"alpha_fitted", f.available ? nlohmann::json(f.alpha) : nlohmann::json(nullptr)},
          {"alpha_fitted_in_unit_interval", f.alpha_in_unit_interval()},
          {"gamma_min_fitted", f.available ? nlohmann::json(f.gamma_min) : nlohmann::json(nullptr)},
          {"steps_fitted", f.steps_used}};
}

}  // namespace

nlohmann::json basin_json(const AttitudeBasin& b, const AttitudeSampling& s) {
  nlohmann::json reached = nlohmann::json::object();
  for (int i = 0; i < 4; ++i) reached[critical_point_name(i)] = b.reached[i];
  return {{"count", b.count}, {"seed", b.seed}, {"s_max", s.s_max}, {"psi_max", s.psi_max},
          {"theta_reached", s.theta_reached}, {"into_N", b.into_N}, {"reached", reached}, {"none", b.none},
          {"failed", b.failed}, {"failed_samples", b.failed_samples}, {"first_failure", b.first_failure}};
}

nlohmann::json verification_json(const RunVerification& v) {
  const IncrementStats& t = v.components[0].inc;
  nlohmann::json comps = nlohmann::json::array();
  for (const auto& c : v.components)
    comps.push_back({{"name", c.name}, {"dV_max", c.inc.dV_max}, {"argmax_step", c.inc.argmax_step},
                     {"positive", c.inc.positive}, {"significant", c.inc.significant},
                     {"noise_floor_max", c.inc.noise_floor_max}, {"threshold_at_argmax", c.inc.floor_at_argmax},
                     {"dV_max_significant", c.inc.dV_max_significant},
                     {"argmax_significant_step", c.inc.argmax_significant_step},
                     {"worst_relative", c.worst_relative}, {"decrease_rate", lemma_json(c)}});
  nlohmann::json claims = nlohmann::json::array();
  for (const Claim& c : v.claims)
    claims.push_back({{"claim", c.claim}, {"function", c.function}, {"statement", c.statement},
                      {"holds", c.holds ? nlohmann::json(*c.holds) : nlohmann::json(nullptr)},
                      {"applies", c.holds.has_value() || c.undetermined}, {"undetermined", c.undetermined},
                      {"evidence", c.evidence}});
  const ConvergenceAnalysis& c = v.convergence;
  return {{"scheme", to_string(v.scheme)},
          {"plant", v.plant},
          {"coupling", to_string(v.coupling)},
          {"dt", v.dt},
          {"tf", v.tf},
          {"status", to_string(v.result.status)},
          {"dV_max", t.dV_max},
          {"dV_max_pos", v.component("V_pos").inc.dV_max},
          {"dV_max_att", v.component("V_att").inc.dV_max},
          {"dV_max_l", v.component("V_l").inc.dV_max},
          {"dV_argmax_step", t.argmax_step},
          {"positive_increments", t.positive},
          {"significant_positive_increments", t.significant},
          {"settling_step", optional_json(c.settle_step_position)},
          {"attitude_settling_step", optional_json(c.settle_step_attitude)},
          {"final_position_error", c.final_position_error},
          {"final_attitude_error", c.final_attitude_error},
          {"stalled", c.stalled},
          {"tail_decay", c.tail_decay},
          {"verdict", v.verdict},
          {"components", comps},
          {"claims", claims}};
}

AttitudeSampling attitude_sampling(const VerifyRequest& a) {
  if (!(a.psi_max > 0 && a.psi_max < 1)) throw UsageError("--psi-max must satisfy 0 < psi_max < 1 (eq 81)");
  if (!(std::isfinite(a.s_max) && a.s_max > 0)) throw UsageError("--s-max: must be a finite number > 0 (got " + gen(a.s_max) + ")");
  AttitudeSampling sampling;
  sampling.count = a.attitudes;
  sampling.seed = static_cast<std::uint64_t>(a.seed);
  sampling.s_max = a.s_max;
  sampling.psi_max = a.psi_max;
  sampling.threads = thread_count(a.threads);
  return sampling;
}

nlohmann::json verify_json(const std::vector<StudyVerification>& verified, const AttitudeSampling& sampling) {
  nlohmann::json runs = nlohmann::json::array();
  for (const StudyVerification& vr : verified) {
    nlohmann::json j = verification_json(vr.verify);
    if (vr.basin) j["convergence_over_SO3"] = basin_json(*vr.basin, sampling);
    runs.push_back(j);
  }
  return {{"runs", runs}};
}

TuneRequest resolved(TuneRequest a, const ProblemFile& pf, bool pareto) {
  const bool constrained = pareto || (pf.tune && !pf.tune->requirements.empty());
  if (a.optimizer.empty()) a.optimizer = constrained ? "nlopt:AUGLAG" : "nlopt:LN_SBPLX";
  if (a.local.empty()) a.local = a.optimizer.find("AUGLAG") != std::string::npos ? "LN_SBPLX" : "LN_BOBYQA";
  return a;
}

std::string optimizer_text(const TuneRequest& a) {
  const bool local = a.optimizer.find("AUGLAG") != std::string::npos || a.optimizer.find("G_MLSL") != std::string::npos;
  return local ? a.optimizer + " (local " + a.local + ")" : a.optimizer;
}

TuneSettings tune_settings(const TuneRequest& a, const ProblemFile& pf,
                           std::function<void(long, double, double)> progress) {
  TuneSettings ts;
  ts.population = pf.campaign;  // the population of failure_probability_upper requirements
  ts.optimizer = a.optimizer;
  ts.threads = thread_count(a.threads);
  ts.opt.max_evals = a.max_evals;
  ts.opt.time_limit = a.time_limit;
  ts.opt.seed = static_cast<std::uint64_t>(a.seed);
  ts.opt.local = a.local;
  ts.multistart = a.multistart;
  ts.opt.progress = std::move(progress);
  return ts;
}

std::string requirements_meta(const std::vector<RequirementCheck>& checks) {
  std::ostringstream os;
  os << std::setprecision(17);
  for (const RequirementCheck& c : checks)
    os << "\n[[meta.requirement]]\nname = " << nlohmann::json(c.name).dump() << "\nvalue = "
       << (std::isfinite(c.value) ? g17(c.value) : std::string("nan")) << "\nbound = " << g17(c.bound)
       << "\nholds = " << (c.holds ? "true" : "false") << "\nbinds = " << (c.binds ? "true" : "false") << "\n";
  return os.str();
}

std::string unmet_requirements(const std::vector<RequirementCheck>& checks) {
  std::string s;
  for (const RequirementCheck& c : checks)
    if (!c.holds) s += (s.empty() ? "" : "; ") + c.name + " (value " + (std::isfinite(c.value) ? gen(c.value) : "-") + ")";
  return s;
}

std::string tuned_problem_toml(const ProblemFile& pf, const TuneResult& r, const TuneRequest& a) {
  const Problem& pb = pf.problem;
  ProblemFile tuned = pf;
  tuned.problem = r.tuned;
  tuned.tune = r.tuned_spec;
  std::ostringstream meta;
  meta << "\n[meta]\ntuned_from = \"" << pb.source << "\"\noptimizer = \"" << a.optimizer << "\"\nlocal = \"" << a.local
       << "\"\nmax_evals = " << a.max_evals << "\ntime_limit = " << a.time_limit << "\nseed = " << a.seed
       << "\nevaluations = " << r.opt.evaluations << "\nstatus = \"" << r.opt.termination << "\"\nfinal_cost = "
       << std::setprecision(17) << r.after.total << "\ninitial_cost = " << r.before.total
       << "\nftstune_version = \"" FTSTUNE_VERSION "\"\n";
  if (r.interrupted) meta << "complete = false\ninterrupted_by_signal = " << r.interrupted << "\n";
  if (!r.requirements.empty())
    meta << "multistart = " << a.multistart << "\nrequirements_met = "
         << (unmet_requirements(r.requirements).empty() ? "true" : "false") << "\n"
         << requirements_meta(r.requirements);
  std::vector<std::string> header = {"Tuned by ftstune " FTSTUNE_VERSION " tune " + pb.source,
                                     "optimizer " + a.optimizer + ", seed " + std::to_string(a.seed)};
  if (r.interrupted)
    header.insert(header.begin(), "INCOMPLETE: the search was interrupted (signal " + std::to_string(r.interrupted) +
                                      ") after " + std::to_string(r.opt.evaluations) +
                                      " evaluations; these are the best gains evaluated so far, not a finished search");
  return problem_file_toml(tuned, header) + meta.str();
}

nlohmann::json tune_json(const TuneResult& r, const TuneSpec& spec, const TuneRequest& a) {
  nlohmann::json h = nlohmann::json::array();
  for (const auto& e : r.opt.history) {
    nlohmann::json params_j = nlohmann::json::object();
    for (size_t i = 0; i < e.x.size() && i < spec.parameters.size(); ++i)
      params_j[spec.parameters[i].name] = parameter_value(spec.parameters[i], e.x[i]);
    h.push_back({{"evaluation", e.evaluation}, {"cost", e.cost}, {"parameters", params_j}});
  }
  return {{"optimizer", a.optimizer}, {"seed", a.seed},         {"status", r.opt.termination},
          {"evaluations", r.opt.evaluations}, {"initial_cost", r.before.total},
          {"final_cost", r.after.total}, {"history", h},
          {"complete", r.interrupted == 0}, {"interrupted_by_signal", r.interrupted}};
}

ToleranceSettings tolerance_settings(const ToleranceRequest& a) {
  if (!(a.psi_max > 0 && a.psi_max < 1)) throw UsageError("--psi-max must satisfy 0 < psi_max < 1 (eq 81)");
  if (!(a.s_max > 0)) throw UsageError("--s-max must be > 0");
  ToleranceSettings s;
  s.s_max = a.s_max;
  s.psi_max = a.psi_max;
  s.random_runs = a.random_runs;
  s.initial_conditions = a.initial_conditions;
  s.strict_S = a.strict_S;
  s.seed = static_cast<std::uint64_t>(a.seed);
  s.threads = thread_count(a.threads);
  return s;
}

namespace {
nlohmann::json class_json(const ToleranceClass& c, double bound) {
  return {{"empirical_torque", c.empirical_torque}, {"ratio", c.empirical_torque / bound}, {"worst", c.worst},
          {"cases", c.cases}, {"skipped_above_nyquist", c.skipped}, {"non_monotone", c.non_monotone},
          {"unbounded", c.unbounded}};
}

nlohmann::json grid_json(const ToleranceGrid& g) {
  nlohmann::json emp = nlohmann::json::object(), detail = nlohmann::json::object();
  for (const auto& c : g.classes) {
    emp[c.name] = c.cases > 0 ? nlohmann::json(c.empirical_torque) : nlohmann::json(nullptr);
    detail[c.name] = class_json(c, g.bound.bound_torque);
  }
  const ToleranceClass* constant = find_class(g.classes, "constant");
  return {{"dt", g.grid.dt},
          {"tf", g.grid.tf},
          {"bound_torque", g.bound.bound_torque},
          {"bound_impulse", g.bound.bound_impulse},
          {"bound_readings", {{"printed", g.readings.printed}, {"exponent_1_over_p", g.readings.exponent_1p},
                              {"J_weighted", g.readings.J_weighted}}},
          {"steady_state_torque", g.steady_state_torque},
          {"steady_state_worst", g.steady_state_worst},
          {"steady_state_ratio", constant && g.steady_state_torque > 0 ? constant->empirical_torque / g.steady_state_torque : 0.0},
          {"empirical_torque", emp},
          {"classes", detail},
          {"undisturbed_enters", g.undisturbed_enters},
          {"ratio", g.ratio},
          {"holds", g.holds},
          {"holds_readings", {{"printed", g.ratio >= 1},
                              {"exponent_1_over_p", g.ratio * g.bound.bound_torque >= g.readings.exponent_1p},
                              {"J_weighted", g.ratio * g.bound.bound_torque >= g.readings.J_weighted}}}};
}
}  // namespace

const ToleranceClass* find_class(const std::vector<ToleranceClass>& v, const std::string& name) {
  for (const auto& c : v)
    if (c.name == name) return &c;
  return nullptr;
}

nlohmann::json tolerance_json(const ToleranceResult& r, const ToleranceSettings& s) {
  const NeighbourhoodCheck& n = r.neighbourhood;
  nlohmann::json per_dt = nlohmann::json::array();
  for (const ToleranceGrid& g : r.per_dt) per_dt.push_back(grid_json(g));
  nlohmann::json classes = nlohmann::json::object();
  for (const auto& c : r.classes) classes[c.name] = class_json(c, r.bound.bound_torque);
  return {{"bound_impulse", r.bound.bound_impulse},
          {"bound_torque", r.bound.bound_torque},
          {"s_max", s.s_max},
          {"psi_max", s.psi_max},
          {"neighbourhood", {{"directions", n.directions}, {"exits_before_pi", n.exits_before_pi},
                             {"stay_in_S", n.stay_in_S}, {"well_defined", n.well_defined()},
                             {"max_exit_angle", n.max_exit_angle},
                             {"theta_max", r.N.theta_max}}},
          {"undisturbed_enters", r.undisturbed_enters},
          {"empirical_torque", classes},
          {"ratio", r.classes.empty() ? 0.0 : r.classes[0].empirical_torque / r.bound.bound_torque},
          {"per_dt", per_dt},
          {"initial_conditions", s.initial_conditions},
          {"strict_S", s.strict_S},
          {"seed", s.seed},
          {"random_runs", s.random_runs}};
}

nlohmann::json run_gap(const Problem& base, const std::function<void(const GapRow&)>& each, int& failures) {
  nlohmann::json rows = nlohmann::json::array();
  failures = 0;
  for (Scheme scheme : {Scheme::discrete, Scheme::continuous}) {
    for (const TimeGrid& c : base.scenario.study) {
      throw_if_interrupted("gap");
      GapRow g;
      g.scheme = scheme;
      g.grid = c;
      g.pb = base.on_grid(c);
      const Problem& pb = g.pb;
      RolloutWorkspace<double> wl, wc;
      wl.prepare(pb);
      wc.prepare(pb);
      const RolloutResult rl = rollout(pb, scheme, wl);
      const auto t0 = std::chrono::steady_clock::now();
      const RolloutResult rc = rollout_cvode(pb, scheme, CvodeMode::sampled, wc, g.stats);
      g.cvode_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (rc.status == StatusCode::solver_failed) ++failures;
      g.lgvi = summarize(pb, scheme, rl, wl);
      g.cvode = summarize(pb, scheme, rc, wc, 1e-3, StateSource::integrated);
      g.diff = compare_trajectories(wl, rl.rows, wc, rc.rows);
      if (each) each(g);
      nlohmann::json lg = run_json(g.lgvi), cv = run_json(g.cvode);
      cv["solver"] = cvode_stats_json(g.stats, pb.cvode, CvodeMode::sampled);
      rows.push_back({{"scheme", to_string(scheme)},
                      {"coupling", to_string(pb.options.coupling)},
                      {"dt", c.dt},
                      {"tf", c.tf},
                      {"lgvi", lg},
                      {"cvode", cv},
                      {"max_position_difference", g.diff.position},
                      {"max_attitude_difference", g.diff.attitude},
                      {"max_angular_velocity_difference", g.diff.angular_velocity},
                      {"compared_rows", g.diff.rows}});
    }
  }
  return rows;
}

FalsifySettings falsify_settings(const FalsifyRequest& a) {
  FalsifySettings s;
  if (!from_string(a.scheme, s.scheme))
    throw UsageError("--scheme: must be one of " + choices_text<Scheme>() + " (got " + a.scheme + ")");
  if (!from_string(a.objective, s.objective))
    throw UsageError("--objective: must be one of " + choices_text<FalsifyObjective>() + " (got " + a.objective + ")");
  if (a.optimizer.rfind("nlopt:", 0) != 0) throw UsageError("--optimizer must be nlopt:NAME (got " + a.optimizer + ")");
  s.optimizer = a.optimizer.substr(6);
  s.budget = a.budget;
  s.seed = static_cast<std::uint64_t>(a.seed);
  if (a.rotation_center.size() == 3)
    s.box.rotation_center = Vec3d(a.rotation_center[0], a.rotation_center[1], a.rotation_center[2]);
  s.box.rotation_max = a.rotation_max;
  s.box.omega_max = a.omega_max;
  s.box.position_max = a.position_max;
  s.box.velocity_max = a.velocity_max;
  s.box.torque_max = a.torque_max;
  return s;
}

std::string worst_case_toml(const Problem& pb, const FalsifyResult& r, const FalsifyRequest& a) {
  Scheme scheme = Scheme::discrete;
  from_string(a.scheme, scheme);
  return problem_to_toml(r.search.problem,
                         {"Worst case found by ftstune " FTSTUNE_VERSION " falsify " + pb.source,
                          "objective " + a.objective + " = " + sci(r.search.objective, 10) + ", scheme " +
                              to_string(scheme) + ", optimizer " + a.optimizer + ", budget " + std::to_string(a.budget) +
                              ", seed " + std::to_string(a.seed),
                          "replay: ftstune simulate THIS_FILE --scheme " + std::string(to_string(scheme)) + " --out DIR"});
}

namespace {
nlohmann::json verdict_fractions(const certify::VolumeFractions& f) {
  return {{"certified", f.certified},
          {"refuted", f.refuted},
          {"excluded", f.excluded},
          {"undecided", f.undecided},
          {"violated_everywhere", f.violated_everywhere}};
}

}  // namespace

certify::CertifyResult run_certify(const ProblemFile& pf, int threads) {
  return certify::certify_problem(pf.problem, *pf.certify, threads);
}

certify::CertifyResult run_certify(const ProblemFile& pf, exec::Executor& executor,
                                   std::function<void(long, long, double)> progress) {
  return certify::certify_problem(pf.problem, *pf.certify, executor, std::move(progress));
}

nlohmann::json certificate_claims_json(const certify::CertifyResult& R) {
  nlohmann::json j;
  j["function"] = to_string(R.spec.function);
  if (R.spec.function == certify::Function::position) j["position_V"] = to_string(R.spec.position_V);
  j["function_text"] = R.function_text;
  j["condition"] = to_string(R.spec.condition);
  j["condition_text"] = R.condition_text;
  if (R.spec.condition == certify::Condition::rate) j["rate"] = {{"gamma", R.spec.gamma}, {"alpha", R.spec.alpha}};
  j["v_min"] = R.spec.v_min;
  std::vector<std::string> names;
  std::vector<double> lower, upper;
  for (const certify::ResolvedCoordinate& c : R.coordinates) {
    names.push_back(c.name);
    lower.push_back(c.lower);
    upper.push_back(c.upper);
  }
  j["coordinates"] = names;
  j["region"] = {{"lower", lower}, {"upper", upper}};
  nlohmann::json fixed = nlohmann::json::object();
  for (const certify::ResolvedCoordinate& c : certify::resolve_coordinates(R.spec))
    if (!c.in_region) fixed[c.name] = c.lower;
  j["fixed"] = fixed;
  nlohmann::json par = nlohmann::json::object();
  for (const auto& [k, v] : R.parameters) par[k] = v;
  j["parameters"] = par;
  return j;
}

nlohmann::json certificate_json(const ProblemFile& pf, const certify::CertifyResult& R, int threads) {
  const certify::CertifySummary& S = R.summary;
  nlohmann::json j = certificate_claims_json(R);
  j["status"] = to_string(S.status);
  j["message"] = S.message;
  j["fractions"] = verdict_fractions(S.fractions);
  j["certified_of_judged"] = S.certified_of_judged;
  nlohmann::json boxes = nlohmann::json::array();
  for (const certify::Leaf& l : S.leaves) {
    boxes.push_back({{"lower", l.lower}, {"upper", l.upper}, {"verdict", to_string(l.verdict)}, {"depth", l.depth}});
    if (l.verdict == certify::Verdict::refuted && l.violated_everywhere) boxes.back()["violated_everywhere"] = true;
  }
  j["boxes"] = std::move(boxes);
  j["tree"] = S.tree;
  nlohmann::json ces = nlohmann::json::array();
  for (const certify::Counterexample& c : S.counterexamples)
    ces.push_back({{"point", c.point},
                   {"dV", c.g_double},
                   {"V", c.V_double},
                   {"dV_enclosure", {c.g.lo(), c.g.hi()}},
                   {"leaf", c.leaf}});
  j["counterexamples"] = std::move(ces);
  j["boxes_evaluated"] = S.boxes_evaluated;
  j["invalid_evaluations"] = S.invalid_evaluations;
  j["inconsistent_enclosures"] = S.inconsistent_enclosures;
  j["max_depth_reached"] = S.max_depth_reached;
  j["limits"] = {{"max_depth", R.spec.max_depth},   {"max_boxes", R.spec.max_boxes},
                 {"max_seconds", R.spec.max_seconds}, {"hit_depth", S.hit_depth},
                 {"hit_boxes", S.hit_boxes},         {"hit_time", S.hit_time}};
  j["samples"] = {{"points", R.samples.points},
                  {"violations", R.samples.violations},
                  {"max_dV", R.samples.max_g},
                  {"max_dV_over_V", R.samples.max_g_over_V},
                  {"seed", R.spec.seed}};
  j["seconds"] = S.seconds;
  j["boxes_per_second"] = S.boxes_per_second;
  j["threads"] = threads;
  j["problem_toml"] = problem_file_toml(pf);
  return j;
}

}  // namespace ftstune
