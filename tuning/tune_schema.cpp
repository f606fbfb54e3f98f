// [tune], [tune.cost], [[tune.scenario]] and tune.parameters, each key described once.
#include <cmath>

#include "src/problem_io.hpp"
#include "tuning/tune_spec.hpp"
#include "tuning/tunables.hpp"

namespace ftstune {
namespace {

Section parameter_element(TuneParameter& p, const TuneSpec& spec, size_t index, const Problem& pb) {
  Key name = text_key("name", p.name, "a tunable name", "one of " + tunable_names());
  name.required = true;
  name.set = [&p](const KeyValue& v) {
    const std::string& s = std::get<std::string>(v);
    if (!tunable_named(s)) return "unknown tunable parameter \"" + s + "\" (" + tunable_names() + ")";
    p.name = s;
    return std::string();
  };
  Key lower = number_key("lower", p.lower, any_number(), "", "lower bound (the law's rule must hold on it)");
  Key upper = number_key("upper", p.upper, any_number(), "", "upper bound");
  lower.required = upper.required = true;
  Key scale = flag_choice_key("scale", p.log_scale, "linear", "log", "searched as x or as log(x)");
  scale.rule += " (log needs lower > 0)";
  Section s{"tune.parameters[" + std::to_string(index) + "]", "", {name, lower, upper, scale}, {}};
  s.finish = [&p, &spec, index, &pb]() -> std::optional<KeyError> {
    if (!(p.lower < p.upper))
      return KeyError{"upper", "must be > lower (got [" + short_number(p.lower) + ", " + short_number(p.upper) + "])"};
    if (p.log_scale && !(p.lower > 0)) return KeyError{"lower", "must be > 0 on a log scale"};
    const Tunable t = *tunable_named(p.name);
    if (std::string e = check_tunable_bounds(t, p.lower, p.upper, pb); !e.empty()) return KeyError{"lower", e};
    const double value = tunable_value(pb, t);
    if (value < p.lower || value > p.upper)
      return KeyError{"name", "the problem's value of " + p.name + " (" + short_number(value) + ") is outside [" +
                                  short_number(p.lower) + ", " + short_number(p.upper) + "]"};
    for (size_t j = 0; j < index; ++j)
      if (spec.parameters[j].name == p.name) return KeyError{"name", p.name + " is listed twice"};
    return std::nullopt;
  };
  return s;
}

Section cost_section(CostWeights& w) {
  std::vector<Key> keys;
  for (auto [key, ref, help] : std::initializer_list<std::tuple<const char*, double*, const char*>>{
           {"position", &w.position, "weight of the integral of |b_err|^2"},
           {"attitude", &w.attitude, "weight of the integral of the attitude error angle (96)"},
           {"effort", &w.effort, "weight of the integral of (f - m g)^2 + |tau|^2"},
           {"settling", &w.settling, "weight of the settling time to settle_tol"},
           {"terminal", &w.terminal, "weight of |b_err(T)|^2 + att_err(T)^2"},
           {"actuator", &w.actuator, "weight of the squared excess over the thrust and torque limits"},
           {"lyapunov", &w.lyapunov, "weight of the significant positive increments of V (97)"}}) {
    double* weight = ref;  // (a structured binding cannot be captured before C++20)
    Key k = number_key(key, *weight, at_least(0), "", help);
    k.set = [weight](const KeyValue& v) {
      const double x = std::get<double>(v);
      if (!(x >= 0)) return "weights must be >= 0 (got " + short_number(x) + ")";
      *weight = x;
      return std::string();
    };
    keys.push_back(k);
  }
  Key thrust_max = number_key("thrust_max", w.thrust_max, any_number(), "N", "thrust limit of the actuator term (< 0: 2 m g)");
  thrust_max.rule = "> thrust_min, or < 0";
  thrust_max.default_text = "2 m g";
  keys.push_back(number_key("settle_tol", w.settle_tol, positive(), "m", "settling tolerance on |b_err|"));
  keys.push_back(number_key("thrust_min", w.thrust_min, any_number(), "N", "thrust floor of the actuator term"));
  keys.push_back(thrust_max);
  keys.push_back(number_key("torque_max", w.torque_max, positive(), "N m", "torque limit of the actuator term"));
  keys.push_back(number_key("divergence_penalty", w.divergence_penalty, positive(), "",
                            "finite cost of a diverged or singular rollout (graded by the fraction completed)"));
  Section s{"tune.cost", "weights of the cost terms", keys, {}};
  s.finish = [&w]() -> std::optional<KeyError> {
    if (w.thrust_max >= 0 && !(w.thrust_max > w.thrust_min))
      return KeyError{"thrust_max", "must be > thrust_min (or < 0 for 2 m g)"};
    return std::nullopt;
  };
  return s;
}

Section scenario_element(ScenarioOverride& sc, size_t index, const Problem& pb) {
  Key dt = number_key("dt", sc.dt, any_number(), "s", "this scenario's time step");
  dt.rule = "as scenario.dt";
  dt.default_text = "scenario.dt";
  dt.absent = [&sc, &pb] { sc.dt = pb.scenario.dt; };
  Key tf = number_key("tf", sc.tf, any_number(), "s", "this scenario's horizon");
  tf.rule = "as scenario.tf";
  tf.default_text = "scenario.tf";
  tf.absent = [&sc, &pb] { sc.tf = pb.scenario.tf; };
  Key seed = custom_key("seed", ValueType::seed, "", "integer >= 0", "replaces both disturbances' seeds");
  seed.default_text = "the problem's";
  seed.get = [&sc] { return KeyValue(sc.seed.value_or(0)); };
  seed.set = [&sc](const KeyValue& v) {
    sc.seed = std::get<std::uint64_t>(v);
    return std::string();
  };
  seed.present = [&sc] { return sc.seed.has_value(); };
  Key vm = optional_number_key("m", sc.vehicle_m, positive(), "kg", "the problem's", "this scenario's vehicle mass");
  Key vJ = custom_key("J", ValueType::mat3, "kg m²", "symmetric positive definite", "this scenario's vehicle inertia");
  vJ.default_text = "the problem's";
  vJ.get = [&sc] { return KeyValue(sc.vehicle_J.value_or(Mat3d::Identity())); };
  vJ.set = [&sc](const KeyValue& v) {
    const Mat3d& M = std::get<Mat3d>(v);
    if (std::string e = check_spd(M); !e.empty()) return e;
    sc.vehicle_J = M;
    return std::string();
  };
  vJ.present = [&sc] { return sc.vehicle_J.has_value(); };
  Key vd = optional_number_key("delay_steps", sc.vehicle_delay_steps, at_least(0), "", "the problem's",
                               "this scenario's computation delay (whole steps)");
  Section vehicle{"tune.scenario[" + std::to_string(index) + "].vehicle",
                  "",
                  {vm, vJ,
                   optional_number_key("motor_tau", sc.vehicle_motor_tau, at_least(0), "s", "the problem's",
                                       "this scenario's actuator lag"),
                   vd}};
  vehicle.finish = [&sc, &pb]() -> std::optional<KeyError> {
    if (const auto& d = sc.vehicle_delay_steps)
      if (*d != std::floor(*d) || *d > static_cast<double>(pb.scenario.max_steps))
        return KeyError{"delay_steps", "must be a whole number of steps <= scenario.max_steps"};
    return std::nullopt;
  };
  auto R0_forms = std::make_shared<std::vector<std::string>>();
  const std::vector<Key> R0 = rotation_keys(
      "R0", [&sc](const Mat3d& M) { sc.R0 = M; }, [&sc] { return KeyValue(sc.R0.value_or(Mat3d::Identity())); },
      [&sc] { return sc.R0.has_value(); }, "this scenario's initial attitude", "the problem's", R0_forms);
  Section s{"tune.scenario[" + std::to_string(index) + "]",
            "",
            {dt, tf, optional_vec3_key("b0", sc.b0, "m", "3 finite numbers", "the problem's", "initial position"),
             optional_vec3_key("v0", sc.v0, "m/s", "3 finite numbers", "the problem's", "initial velocity"), R0[0],
             R0[1], R0[2], R0[3],
             optional_vec3_key("Omega0", sc.Omega0, "rad/s", "3 finite numbers", "the problem's", "initial angular velocity"),
             seed},
            {vehicle}};
  s.finish = [&sc, &pb, R0_forms]() -> std::optional<KeyError> {
    if (auto e = check_one_rotation(*R0_forms)) return e;
    return check_time_grid(sc.dt, sc.tf, pb.scenario.max_steps);
  };
  return s;
}

Section requirement_element(Requirement& r, size_t index) {
  Key bound = number_key("bound", r.bound, any_number(), "", "the bound (units of the figure: s, m, rad, N, N m, a count)");
  bound.required = true;
  Key figure = choice_key("figure", r.figure, "the measured figure of each scenario's run");
  figure.required = true;
  Key relation = choice_key("relation", r.relation, "figure <= bound, >= bound, or == bound (counts)");
  Section s{"tune.requirement[" + std::to_string(index) + "]",
            "",
            {figure, relation, bound,
             choice_key("function", r.function, "the Lyapunov function of significant_increments and dV_max"),
             choice_key("over", r.over, "every scenario, or the worst or the mean over them"),
             integer_key("samples", r.samples, 1, "",
                         "failure_probability_upper: samples of the problem's [campaign] per evaluation")}};
  s.finish = [&r]() -> std::optional<KeyError> {
    const bool count = r.figure == RequirementFigure::significant_increments;
    if (r.relation == Relation::equal && !count)
      return KeyError{"relation", "\"==\" is for counts (significant_increments); use <= or >="};
    if (r.samples > 100000) return KeyError{"samples", "at most 100000 per evaluation (got " + std::to_string(r.samples) + ")"};
    if (r.figure == RequirementFigure::failure_probability_upper && !(r.bound > 0 && r.bound < 1))
      return KeyError{"bound", "a probability: 0 < bound < 1 (got " + short_number(r.bound) + ")"};
    if (count && !(r.bound >= 0 && r.bound == std::floor(r.bound)))
      return KeyError{"bound", "a count: a whole number >= 0 (got " + short_number(r.bound) + ")"};
    return std::nullopt;
  };
  return s;
}

}  // namespace

Section tune_section(TuneSpec& spec, const Problem& pb) {
  Key aggregate = flag_choice_key("aggregate", spec.worst_case, "mean", "worst", "how the scenarios' costs combine");
  Section parameters{"tune.parameters", "the parameters to tune", {}, {}};
  parameters.array = parameters.inline_array = true;
  parameters.count = [&spec] { return spec.parameters.size(); };
  parameters.resize = [&spec](size_t n) { spec.parameters.resize(n); };
  parameters.element = [&spec, &pb](size_t i) { return parameter_element(spec.parameters[i], spec, i, pb); };
  Section scenarios{"tune.scenario", "the scenarios of a robust tuning", {}, {}};
  scenarios.array = true;
  scenarios.count = [&spec] { return spec.scenarios.size(); };
  scenarios.resize = [&spec](size_t n) { spec.scenarios.resize(n); };
  scenarios.element = [&spec, &pb](size_t i) { return scenario_element(spec.scenarios[i], i, pb); };
  Section requirements{"tune.requirement", "hard requirements on the tuned closed loop", {}, {}};
  requirements.array = true;
  requirements.count = [&spec] { return spec.requirements.size(); };
  requirements.resize = [&spec](size_t n) { spec.requirements.resize(n); };
  requirements.element = [&spec](size_t i) { return requirement_element(spec.requirements[i], i); };
  Section s{"tune",
            "what ftstune tune tunes and the cost it minimises",
            {choice_key("scheme", spec.scheme, "the scheme whose gains are tuned"), aggregate},
            {parameters, cost_section(spec.weights), scenarios, requirements}};
  s.finish = [&spec]() -> std::optional<KeyError> {
    if (spec.parameters.empty()) return KeyError{"parameters", "at least one parameter to tune is required"};
    return std::nullopt;
  };
  return s;
}

std::optional<TuneSpec> read_tune(const ProblemDocument& doc, const Problem& pb) {
  if (!doc.has("tune")) return std::nullopt;
  TuneSpec spec;
  Section s = tune_section(spec, pb);
  doc.read(s);
  return spec;
}

std::string tune_to_toml(const TuneSpec& spec, const Problem& pb) {
  TuneSpec copy = spec;
  return section_toml(tune_section(copy, pb));
}

TuningProblem parse_tuning_problem(const std::string& text, const std::string& name,
                                   const std::vector<std::string>& overrides) {
  const ProblemDocument doc = ProblemDocument::parse(text, name, overrides);
  TuningProblem tp{read_problem(doc), {}};
  std::optional<TuneSpec> spec = read_tune(doc, tp.problem);
  if (!spec) throw ProblemError(name + ": no [tune] section: nothing to tune");
  tp.tune = *spec;
  return tp;
}

TuningProblem load_tuning_problem(const std::string& path, const std::vector<std::string>& overrides) {
  const ProblemDocument doc = ProblemDocument::load(path, overrides);
  TuningProblem tp{read_problem(doc), {}};
  std::optional<TuneSpec> spec = read_tune(doc, tp.problem);
  if (!spec) throw ProblemError(path + ": no [tune] section: nothing to tune");
  tp.tune = *spec;
  return tp;
}

}  // namespace ftstune
