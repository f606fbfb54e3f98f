// Problem files in TOML (toml++). Every field's rule is checked here, once, where the
// input enters; unknown keys are rejected; errors name the file, the key and the rule.

#include "problem_io.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>
#include <toml++/toml.h>

namespace ftstune {
namespace {

std::string fmt(double x) {
  std::ostringstream os;
  os << std::setprecision(17) << x;
  return os.str();
}

/// Reads typed values out of one TOML table, remembering which keys were used.
class Section {
 public:
  Section(const std::string& file, const std::string& name, const toml::table* tbl)
      : file_(file), name_(name), tbl_(tbl) {}

  [[noreturn]] void fail(const std::string& key, const std::string& rule) const {
    throw ProblemError(file_ + ": " + qualified(key) + ": " + rule);
  }
  std::string qualified(const std::string& key) const { return name_.empty() ? key : name_ + "." + key; }

  const toml::node* get(const std::string& key) {
    used_.insert(key);
    if (!tbl_) return nullptr;
    return tbl_->get(key);
  }

  double number(const std::string& key, double fallback) {
    const toml::node* n = get(key);
    if (!n) return fallback;
    return as_number(*n, key);
  }
  double as_number(const toml::node& n, const std::string& key) const {
    if (auto v = n.as_floating_point()) return v->get();
    if (auto v = n.as_integer()) return static_cast<double>(v->get());
    fail(key, "must be a number");
  }
  std::string string(const std::string& key, const std::string& fallback,
                     const std::vector<std::string>& allowed) {
    const toml::node* n = get(key);
    if (!n) return fallback;
    auto s = n->as_string();
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : " | ") + ("\"" + a + "\"");
    if (!s) fail(key, "must be one of " + list);
    for (const auto& a : allowed)
      if (s->get() == a) return a;
    fail(key, "must be one of " + list + " (got \"" + s->get() + "\")");
  }
  Vec3d vec3(const std::string& key, const Vec3d& fallback) {
    const toml::node* n = get(key);
    if (!n) return fallback;
    auto arr = n->as_array();
    if (!arr || arr->size() != 3) fail(key, "must be a list of 3 numbers");
    Vec3d v;
    for (int i = 0; i < 3; ++i) v(i) = as_number(*arr->get(i), key);
    check_finite(v, key);
    return v;
  }
  /// A matrix given as a scalar (times I), a diagonal list of 3, or a full 3×3 list of rows.
  Mat3d mat3(const std::string& key, const Mat3d& fallback) {
    const toml::node* n = get(key);
    if (!n) return fallback;
    Mat3d M;
    if (n->is_number()) {
      M = as_number(*n, key) * Mat3d::Identity();
    } else if (auto arr = n->as_array(); arr && arr->size() == 3 && (*arr)[0].is_number()) {
      Vec3d d;
      for (int i = 0; i < 3; ++i) d(i) = as_number(*arr->get(i), key);
      M = d.asDiagonal();
    } else if (arr && arr->size() == 3) {
      for (int i = 0; i < 3; ++i) {
        auto row = arr->get(i)->as_array();
        if (!row || row->size() != 3) fail(key, "must be a scalar, a list of 3 numbers, or 3 rows of 3 numbers");
        for (int j = 0; j < 3; ++j) M(i, j) = as_number(*row->get(j), key);
      }
    } else {
      fail(key, "must be a scalar, a list of 3 numbers, or 3 rows of 3 numbers");
    }
    for (int i = 0; i < 9; ++i)
      if (!std::isfinite(M(i))) fail(key, "must be finite");
    return M;
  }
  void check_finite(const Vec3d& v, const std::string& key) const {
    if (!v.allFinite()) fail(key, "must be finite");
  }
  /// Rejects keys no reader asked for.
  void reject_unknown() const {
    if (!tbl_) return;
    for (auto&& [k, v] : *tbl_) {
      (void)v;
      const std::string key(k.str());
      if (!used_.count(key)) fail(key, "unknown key");
    }
  }
  const toml::table* table() const { return tbl_; }

 private:
  std::string file_, name_;
  const toml::table* tbl_;
  std::set<std::string> used_;
};

// ---- rules --------------------------------------------------------------------------

void require(bool ok, Section& s, const std::string& key, const std::string& rule, double got) {
  if (!ok) s.fail(key, rule + " (got " + fmt(got) + ")");
}

bool symmetric(const Mat3d& M) { return (M - M.transpose()).norm() <= 1e-12 * std::max(1.0, M.norm()); }
double min_eig(const Mat3d& M) {
  return Eigen::SelfAdjointEigenSolver<Mat3d>(0.5 * (M + M.transpose()), Eigen::EigenvaluesOnly)
      .eigenvalues()(0);
}
void require_spd(const Mat3d& M, Section& s, const std::string& key) {
  if (!symmetric(M)) s.fail(key, "must be symmetric");
  const double e = min_eig(M);
  if (!(e > 0)) s.fail(key, "must be positive definite (smallest eigenvalue " + fmt(e) + ")");
}
Vec3d diag_K(const Mat3d& M, Section& s, const std::string& key) {
  if ((M - Mat3d(M.diagonal().asDiagonal())).norm() != 0.0) s.fail(key, "must be diagonal");
  const Vec3d k = M.diagonal();
  if (!(k(0) > k(1) && k(1) > k(2) && k(2) >= 1.0))
    s.fail(key, "must be diag(k1, k2, k3) with k1 > k2 > k3 >= 1 (got " + fmt(k(0)) + ", " +
                    fmt(k(1)) + ", " + fmt(k(2)) + ")");
  return k;
}
void require_p(double p, Section& s) { require(p > 1.0 && p < 2.0, s, "p", "must satisfy 1 < p < 2", p); }

void require_steps(double dt, double tf, Section& s, const std::string& key) {
  require(dt > 0 && std::isfinite(dt), s, key, "dt must be > 0", dt);
  require(tf >= dt && std::isfinite(tf), s, key, "tf must be >= dt", tf);
  const double n = tf / dt;
  if (std::fabs(n - std::round(n)) > 1e-6 * std::max(1.0, n))
    s.fail(key, "tf must be a whole number of steps dt (tf/dt = " + fmt(n) + ")");
}

Disturbance read_disturbance(const std::string& file, const std::string& name, const toml::table* t) {
  Section s(file, name, t);
  Disturbance d;
  const std::string kind = s.string("kind", "none", {"none", "constant", "sinusoidal", "random"});
  d.kind = kind == "none"         ? DisturbanceKind::none
           : kind == "constant"   ? DisturbanceKind::constant
           : kind == "sinusoidal" ? DisturbanceKind::sinusoidal
                                  : DisturbanceKind::random;
  d.vector = s.vec3("vector", Vec3d::Zero());
  d.omega = s.number("omega", 0.0);
  require(std::isfinite(d.omega), s, "omega", "must be finite", d.omega);
  d.phase = s.number("phase", 0.0);
  require(std::isfinite(d.phase), s, "phase", "must be finite", d.phase);
  d.bound = s.number("bound", 0.0);
  require(d.bound >= 0 && std::isfinite(d.bound), s, "bound", "must be >= 0", d.bound);
  if (const toml::node* n = s.get("seed")) {
    auto i = n->as_integer();
    if (!i || i->get() < 0) s.fail("seed", "must be a non-negative integer");
    d.seed = static_cast<std::uint64_t>(i->get());
  }
  s.reject_unknown();
  return d;
}

const toml::table* subtable(const toml::table& root, const std::string& key, const std::string& file) {
  const toml::node* n = root.get(key);
  if (!n) return nullptr;
  if (!n->is_table()) throw ProblemError(file + ": " + key + ": must be a table ([" + key + "])");
  return n->as_table();
}

}  // namespace

bool tune_parameter_value(const Problem& pb, const std::string& name, double& value) {
  const DiscreteGains& d = pb.discrete;
  const ContinuousGains& c = pb.continuous;
  if (name == "discrete.p") value = d.p;
  else if (name == "discrete.beta") value = d.beta;
  else if (name == "discrete.kappa") value = d.kappa;
  else if (name == "discrete.kl") value = d.kl;
  else if (name == "discrete.Gamma") value = d.Gamma;
  else if (name == "discrete.kp") value = d.kp;
  else if (name == "discrete.P") value = d.P(0, 0);
  else if (name == "discrete.P_x") value = d.P(0, 0);
  else if (name == "discrete.P_y") value = d.P(1, 1);
  else if (name == "discrete.P_z") value = d.P(2, 2);
  else if (name == "discrete.K_scale") value = 1.0;
  else if (name == "continuous.p") value = c.p;
  else if (name == "continuous.kt") value = c.kt;
  else if (name == "continuous.kr") value = c.kr;
  else if (name == "continuous.kp") value = c.kp;
  else if (name == "continuous.Pr") value = c.Pr(0, 0);
  else if (name == "continuous.L") value = c.L(0, 0);
  else if (name == "continuous.K_scale") value = 1.0;
  else return false;
  return true;
}

namespace {

void read_tune(const std::string& file, const toml::table& t, Problem& pb) {
  Section s(file, "tune", &t);
  TuneSpec& spec = pb.tune;
  spec.present = true;
  spec.scheme = s.string("scheme", "discrete", {"discrete", "continuous"}) == "discrete" ? Scheme::discrete
                                                                                        : Scheme::continuous;
  spec.worst_case = s.string("aggregate", "mean", {"mean", "worst"}) == "worst";
  if (const toml::node* n = s.get("parameters")) {
    auto arr = n->as_array();
    if (!arr || arr->empty()) s.fail("parameters", "must be a non-empty list of {name, lower, upper, scale} tables");
    for (size_t i = 0; i < arr->size(); ++i) {
      auto tbl = arr->get(i)->as_table();
      const std::string where = "parameters[" + std::to_string(i) + "]";
      if (!tbl) s.fail(where, "must be a table {name, lower, upper, scale}");
      Section p(file, "tune." + where, tbl);
      TuneParameter tp;
      const toml::node* nm = p.get("name");
      if (!nm || !nm->as_string()) p.fail("name", "must be a parameter name such as \"discrete.kl\"");
      tp.name = nm->as_string()->get();
      double value = 0;
      if (!tune_parameter_value(pb, tp.name, value))
        p.fail("name", "unknown tunable parameter \"" + tp.name +
                           "\" (discrete.p, beta, kappa, kl, Gamma, kp, P, P_x, P_y, P_z, K_scale; "
                           "continuous.p, kt, kr, kp, Pr, L, K_scale)");
      if (!p.get("lower") || !p.get("upper")) p.fail("lower", "lower and upper bounds are required");
      tp.lower = p.number("lower", 0);
      tp.upper = p.number("upper", 0);
      tp.log_scale = p.string("scale", "linear", {"linear", "log"}) == "log";
      p.reject_unknown();
      if (!(tp.lower < tp.upper)) p.fail("upper", "must be > lower (got [" + fmt(tp.lower) + ", " + fmt(tp.upper) + "])");
      if (tp.log_scale && !(tp.lower > 0)) p.fail("lower", "must be > 0 on a log scale");
      // the bounds must keep the law's rules for every value in between
      const std::string& n2 = tp.name;
      const bool is_p = n2 == "discrete.p" || n2 == "continuous.p";
      if (is_p && !(tp.lower > 1 && tp.upper < 2)) p.fail("lower", "bounds of p must lie inside (1, 2)");
      if (n2 == "discrete.kl" && !(tp.lower > 0 && tp.upper <= 1)) p.fail("lower", "bounds of kl must lie in (0, 1]");
      if ((n2 == "discrete.kp" || n2 == "continuous.kp") && !(tp.lower > 1)) p.fail("lower", "kp must stay > 1");
      if (!is_p && n2 != "discrete.kp" && n2 != "continuous.kp" && !(tp.lower > 0)) p.fail("lower", "must be > 0");
      if (n2 == "continuous.L") {
        const double jmax = Eigen::SelfAdjointEigenSolver<Mat3d>(pb.plant.J).eigenvalues()(2);
        if (tp.lower < jmax) p.fail("lower", "L = x I needs x >= the largest eigenvalue of J (" + fmt(jmax) + ") so that L - J stays positive semidefinite");
      }
      if (n2 == "discrete.K_scale" || n2 == "continuous.K_scale") {
        const double k3 = n2[0] == 'd' ? pb.discrete.K(2) : pb.continuous.K(2);
        if (tp.lower * k3 < 1) p.fail("lower", "K_scale * k3 must stay >= 1 (k3 = " + fmt(k3) + ")");
      }
      if (value < tp.lower || value > tp.upper)
        p.fail("name", "the problem's value of " + tp.name + " (" + fmt(value) + ") is outside [" + fmt(tp.lower) + ", " + fmt(tp.upper) + "]");
      for (const auto& other : spec.parameters)
        if (other.name == tp.name) p.fail("name", tp.name + " is listed twice");
      spec.parameters.push_back(tp);
    }
  }
  if (const toml::node* n = s.get("cost")) {
    if (!n->is_table()) s.fail("cost", "must be a table");
    Section c(file, "tune.cost", n->as_table());
    CostWeights& w = spec.weights;
    for (auto [key, ref] : std::initializer_list<std::pair<const char*, double*>>{
             {"position", &w.position}, {"attitude", &w.attitude}, {"effort", &w.effort}, {"settling", &w.settling},
             {"terminal", &w.terminal}, {"actuator", &w.actuator}, {"lyapunov", &w.lyapunov}}) {
      *ref = c.number(key, *ref);
      require(*ref >= 0 && std::isfinite(*ref), c, key, "weights must be >= 0", *ref);
    }
    w.settle_tol = c.number("settle_tol", w.settle_tol);
    require(w.settle_tol > 0, c, "settle_tol", "must be > 0", w.settle_tol);
    w.thrust_min = c.number("thrust_min", w.thrust_min);
    w.thrust_max = c.number("thrust_max", w.thrust_max);
    if (w.thrust_max >= 0 && !(w.thrust_max > w.thrust_min)) c.fail("thrust_max", "must be > thrust_min (or < 0 for 2 m g)");
    w.torque_max = c.number("torque_max", w.torque_max);
    require(w.torque_max > 0, c, "torque_max", "must be > 0", w.torque_max);
    w.divergence_penalty = c.number("divergence_penalty", w.divergence_penalty);
    require(w.divergence_penalty > 0 && std::isfinite(w.divergence_penalty), c, "divergence_penalty", "must be > 0 and finite", w.divergence_penalty);
    c.reject_unknown();
  }
  if (const toml::node* n = s.get("scenario")) {
    auto arr = n->as_array();
    if (!arr || arr->empty()) s.fail("scenario", "must be a list of tables ([[tune.scenario]])");
    for (size_t i = 0; i < arr->size(); ++i) {
      auto tbl = arr->get(i)->as_table();
      const std::string where = "scenario[" + std::to_string(i) + "]";
      if (!tbl) s.fail(where, "must be a table");
      Section c(file, "tune." + where, tbl);
      TuneScenario sc;
      sc.dt = c.number("dt", pb.scenario.dt);
      sc.tf = c.number("tf", pb.scenario.tf);
      require_steps(sc.dt, sc.tf, c, "tf");
      sc.has_b0 = c.get("b0") != nullptr;
      sc.b0 = c.vec3("b0", pb.scenario.b0);
      sc.has_v0 = c.get("v0") != nullptr;
      sc.v0 = c.vec3("v0", pb.scenario.v0);
      sc.has_Omega0 = c.get("Omega0") != nullptr;
      sc.Omega0 = c.vec3("Omega0", pb.scenario.Omega0);
      if (const toml::node* sd = c.get("seed")) {
        auto i2 = sd->as_integer();
        if (!i2 || i2->get() < 0) c.fail("seed", "must be a non-negative integer");
        sc.has_seed = true;
        sc.seed = static_cast<std::uint64_t>(i2->get());
      }
      c.reject_unknown();
      spec.scenarios.push_back(sc);
    }
  }
  s.reject_unknown();
  if (spec.parameters.empty()) s.fail("parameters", "at least one parameter to tune is required");
}

Problem from_table(const toml::table& root, const std::string& file) {
  Problem pb;
  pb.source = file;
  const std::set<std::string> sections = {"plant",      "scenario",    "trajectory", "options", "discrete",
                                          "continuous", "disturbance", "cvode",      "tune",    "meta"};
  for (auto&& [k, v] : root) {
    (void)v;
    if (!sections.count(std::string(k.str())))
      throw ProblemError(file + ": " + std::string(k.str()) +
                         ": unknown section (expected plant, scenario, trajectory, options, "
                         "discrete, continuous, disturbance, cvode, tune, meta)");
  }

  {  // [plant]
    Section s(file, "plant", subtable(root, "plant", file));
    pb.plant.m = s.number("m", pb.plant.m);
    require(pb.plant.m > 0 && std::isfinite(pb.plant.m), s, "m", "must be > 0", pb.plant.m);
    pb.plant.g = s.number("g", pb.plant.g);
    require(pb.plant.g >= 0 && std::isfinite(pb.plant.g), s, "g", "must be >= 0", pb.plant.g);
    pb.plant.J = s.mat3("J", pb.plant.J);
    require_spd(pb.plant.J, s, "J");
    s.reject_unknown();
  }
  {  // [scenario]
    Section s(file, "scenario", subtable(root, "scenario", file));
    Scenario& sc = pb.scenario;
    const std::string traj = s.string("trajectory", "helix", {"helix", "hover", "line"});
    sc.reference.kind = traj == "helix"   ? TrajectoryKind::helix
                        : traj == "hover" ? TrajectoryKind::hover
                                          : TrajectoryKind::line;
    sc.dt = s.number("dt", sc.dt);
    sc.tf = s.number("tf", sc.tf);
    require_steps(sc.dt, sc.tf, s, "tf");
    sc.b0 = s.vec3("b0", sc.b0);
    sc.v0 = s.vec3("v0", sc.v0);
    sc.Omega0 = s.vec3("Omega0", sc.Omega0);
    sc.R0 = s.mat3("R0", sc.R0);
    const double orth = orthogonality_error(sc.R0);
    if (!(orth <= 1e-6) || sc.R0.determinant() <= 0)
      s.fail("R0", "must be a rotation matrix (|R0^T R0 - I| = " + fmt(orth) + ", det " +
                       fmt(sc.R0.determinant()) + ")");
    // Project to SO(3) (polar factor) so the rollout starts on the group; a matrix already
    // orthogonal to rounding is kept as written, so a written problem replays bit for bit.
    if (orth > 1e-14) {
      Eigen::JacobiSVD<Mat3d> svd(sc.R0, Eigen::ComputeFullU | Eigen::ComputeFullV);
      sc.R0 = svd.matrixU() * svd.matrixV().transpose();
    }
    if (const toml::node* n = s.get("study")) {
      auto arr = n->as_array();
      if (!arr || arr->empty()) s.fail("study", "must be a non-empty list of [dt, tf] pairs");
      for (const auto& item : *arr) {
        auto pair = item.as_array();
        if (!pair || pair->size() != 2) s.fail("study", "each entry must be a pair [dt, tf]");
        const double dt = s.as_number(*pair->get(0), "study");
        const double tf = s.as_number(*pair->get(1), "study");
        require_steps(dt, tf, s, "study");
        sc.study.push_back({dt, tf});
      }
    } else {
      sc.study.push_back({sc.dt, sc.tf});
    }
    s.reject_unknown();
  }
  {  // [trajectory]: parameters of the chosen kind only
    Section s(file, "trajectory", subtable(root, "trajectory", file));
    Reference& r = pb.scenario.reference;
    switch (r.kind) {
      case TrajectoryKind::helix: {
        r.center = s.vec3("center", r.center);
        if (const toml::node* n = s.get("radius")) {
          auto arr = n->as_array();
          if (!arr || arr->size() != 2) s.fail("radius", "must be a list [r_x, r_y]");
          r.radius_x = s.as_number(*arr->get(0), "radius");
          r.radius_y = s.as_number(*arr->get(1), "radius");
          require(std::isfinite(r.radius_x) && std::isfinite(r.radius_y), s, "radius", "must be finite", r.radius_x);
        }
        r.omega = s.number("omega", r.omega);
        require(std::isfinite(r.omega), s, "omega", "must be finite", r.omega);
        r.climb = s.number("climb", r.climb);
        require(std::isfinite(r.climb), s, "climb", "must be finite", r.climb);
        break;
      }
      case TrajectoryKind::hover:
        r.point = s.vec3("point", pb.scenario.b0);
        break;
      case TrajectoryKind::line:
        r.start = s.vec3("start", pb.scenario.b0);
        r.velocity = s.vec3("velocity", r.velocity);
        break;
    }
    s.reject_unknown();
  }
  {  // [options]
    Section s(file, "options", subtable(root, "options", file));
    Options& o = pb.options;
    o.thrust = s.string("thrust", "norm", {"norm", "projection"}) == "norm" ? ThrustMode::norm
                                                                            : ThrustMode::projection;
    o.desired_attitude = s.string("desired_attitude", "predictive", {"predictive", "lagged"}) == "predictive"
                             ? DesiredAttitudeMode::predictive
                             : DesiredAttitudeMode::lagged;
    o.coupling = s.string("coupling", "underactuated", {"underactuated", "fully_actuated"}) == "underactuated"
                     ? Coupling::underactuated
                     : Coupling::fully_actuated;
    o.continuous_torque = s.string("continuous_torque", "derived", {"derived", "literal"}) == "derived"
                              ? ContinuousTorque::derived
                              : ContinuousTorque::literal;
    o.desired_rates = s.string("desired_rates", "predictive", {"predictive", "backward"}) == "predictive"
                          ? DesiredRates::predictive
                          : DesiredRates::backward;
    o.heading = s.vec3("heading", o.heading);
    if (!(o.heading.norm() > 0)) s.fail("heading", "must be a non-zero vector");
    o.max_position_error = s.number("max_position_error", o.max_position_error);
    require(o.max_position_error > 0, s, "max_position_error", "must be > 0", o.max_position_error);
    o.max_angular_velocity = s.number("max_angular_velocity", o.max_angular_velocity);
    require(o.max_angular_velocity > 0, s, "max_angular_velocity", "must be > 0", o.max_angular_velocity);
    s.reject_unknown();
  }
  {  // [discrete]
    Section s(file, "discrete", subtable(root, "discrete", file));
    DiscreteGains& g = pb.discrete;
    g.p = s.number("p", g.p);
    require_p(g.p, s);
    g.P = s.mat3("P", g.P);
    require_spd(g.P, s, "P");
    g.beta = s.number("beta", g.beta);
    require(g.beta > 0 && std::isfinite(g.beta), s, "beta", "must be > 0", g.beta);
    g.kappa = s.number("kappa", g.kappa);
    require(g.kappa > 0 && std::isfinite(g.kappa), s, "kappa", "must be > 0", g.kappa);
    g.kl = s.number("kl", g.kl);
    require(g.kl > 0 && g.kl <= 1, s, "kl", "must satisfy 0 < kl <= 1", g.kl);
    g.Gamma = s.number("Gamma", g.Gamma);
    require(g.Gamma > 0 && std::isfinite(g.Gamma), s, "Gamma", "must be > 0", g.Gamma);
    g.K = diag_K(s.mat3("K", Mat3d(g.K.asDiagonal())), s, "K");
    g.kp = s.number("kp", g.kp);
    require(g.kp > 1 && std::isfinite(g.kp), s, "kp", "must be > 1", g.kp);
    s.reject_unknown();
  }
  {  // [continuous]
    Section s(file, "continuous", subtable(root, "continuous", file));
    ContinuousGains& g = pb.continuous;
    g.p = s.number("p", g.p);
    require_p(g.p, s);
    g.Pr = s.mat3("Pr", g.Pr);
    require_spd(g.Pr, s, "Pr");
    g.kt = s.number("kt", g.kt);
    require(g.kt > 0 && std::isfinite(g.kt), s, "kt", "must be > 0", g.kt);
    g.L = s.mat3("L", g.L);
    require_spd(g.L, s, "L");
    const double e = min_eig(g.L - pb.plant.J);
    if (e < -1e-12 * g.L.norm())
      s.fail("L", "L - J must be positive semidefinite (smallest eigenvalue " + fmt(e) + ")");
    g.kp = s.number("kp", g.kp);
    require(g.kp > 1 && std::isfinite(g.kp), s, "kp", "must be > 1", g.kp);
    g.kr = s.number("kr", g.kr);
    require(g.kr > 0 && std::isfinite(g.kr), s, "kr", "must be > 0", g.kr);
    g.K = diag_K(s.mat3("K", Mat3d(g.K.asDiagonal())), s, "K");
    s.reject_unknown();
  }
  {  // [cvode]
    Section s(file, "cvode", subtable(root, "cvode", file));
    CvodeSettings& c = pb.cvode;
    c.rtol = s.number("rtol", c.rtol);
    require(c.rtol > 0 && std::isfinite(c.rtol), s, "rtol", "must be > 0", c.rtol);
    c.atol = s.number("atol", c.atol);
    require(c.atol > 0 && std::isfinite(c.atol), s, "atol", "must be > 0", c.atol);
    c.method = s.string("method", "bdf", {"bdf", "adams"}) == "bdf" ? CvodeMethod::bdf : CvodeMethod::adams;
    c.mode = s.string("mode", "sampled", {"sampled", "continuous"}) == "sampled" ? CvodeMode::sampled
                                                                                : CvodeMode::continuous;
    if (const toml::node* n = s.get("max_steps")) {
      auto i = n->as_integer();
      if (!i || i->get() < 1) s.fail("max_steps", "must be an integer >= 1");
      c.max_steps = i->get();
    }
    c.v_stop = s.number("v_stop", c.v_stop);
    require(c.v_stop >= 0 && std::isfinite(c.v_stop), s, "v_stop", "must be >= 0", c.v_stop);
    s.reject_unknown();
  }
  if (const toml::table* t = subtable(root, "tune", file)) read_tune(file, *t, pb);
  {  // [disturbance.force], [disturbance.torque]
    const toml::table* d = subtable(root, "disturbance", file);
    Section s(file, "disturbance", d);
    auto sub = [&](const std::string& key) -> const toml::table* {
      const toml::node* n = s.get(key);
      if (!n) return nullptr;
      if (!n->is_table()) s.fail(key, "must be a table");
      return n->as_table();
    };
    pb.disturbance.force = read_disturbance(file, "disturbance.force", sub("force"));
    pb.disturbance.torque = read_disturbance(file, "disturbance.torque", sub("torque"));
    s.reject_unknown();
  }
  return pb;
}

/// "section.key=value": value parsed as a TOML value, else taken as a bare string.
void apply_override(toml::table& root, const std::string& assignment, const std::string& file) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ProblemError(file + ": --set " + assignment + ": must be section.key=value");
  const std::string path = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);
  std::vector<std::string> parts;
  for (size_t start = 0;;) {
    const size_t dot = path.find('.', start);
    parts.push_back(path.substr(start, dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  if (parts.size() < 2)
    throw ProblemError(file + ": --set " + assignment + ": key must be section.key");
  toml::table* t = &root;
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    toml::node* n = t->get(parts[i]);
    if (!n) {
      t->insert_or_assign(parts[i], toml::table{});
      n = t->get(parts[i]);
    }
    if (!n->is_table()) throw ProblemError(file + ": --set " + path + ": " + parts[i] + " is not a table");
    t = n->as_table();
  }
  toml::table parsed;
  bool is_toml = true;
  try {
    parsed = toml::parse("v = " + value);
  } catch (const toml::parse_error&) {
    is_toml = false;
  }
  if (is_toml && parsed.get("v")) {
    parsed.get("v")->visit([&](auto&& node) { t->insert_or_assign(parts.back(), node); });
  } else {
    t->insert_or_assign(parts.back(), value);
  }
}

}  // namespace

Problem parse_problem(const std::string& text, const std::string& name,
                      const std::vector<std::string>& overrides) {
  toml::table root;
  try {
    root = toml::parse(text, name);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << name << ":" << e.source().begin.line << ":" << e.source().begin.column
       << ": malformed TOML: " << e.description();
    throw ProblemError(os.str());
  }
  for (const auto& o : overrides) apply_override(root, o, name);
  return from_table(root, name);
}

Problem load_problem(const std::string& path, const std::vector<std::string>& overrides) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ProblemError(path + ": cannot open the problem file");
  std::ostringstream os;
  os << in.rdbuf();
  return parse_problem(os.str(), path, overrides);
}

namespace {
std::string vec_toml(const Vec3d& v) { return "[" + fmt(v(0)) + ", " + fmt(v(1)) + ", " + fmt(v(2)) + "]"; }
std::string mat_toml(const Mat3d& M) {
  std::string s = "[";
  for (int i = 0; i < 3; ++i) s += (i ? ", " : "") + vec_toml(M.row(i).transpose());
  return s + "]";
}
std::string dist_toml(const std::string& name, const Disturbance& d) {
  std::ostringstream os;
  os << "\n[disturbance." << name << "]\nkind = \"" << to_string(d.kind) << "\"\nvector = "
     << vec_toml(d.vector) << "\nomega = " << fmt(d.omega) << "\nphase = " << fmt(d.phase)
     << "\nbound = " << fmt(d.bound) << "\nseed = " << d.seed << "\n";
  return os.str();
}
}  // namespace

std::string problem_to_toml(const Problem& pb, const std::vector<std::string>& header) {
  std::ostringstream os;
  for (const auto& h : header) os << "# " << h << "\n";
  const Plant& p = pb.plant;
  os << "\n[plant]\nm = " << fmt(p.m) << "\ng = " << fmt(p.g) << "\nJ = " << mat_toml(p.J) << "\n";
  const Scenario& s = pb.scenario;
  os << "\n[scenario]\ntrajectory = \"" << to_string(s.reference.kind) << "\"\ndt = " << fmt(s.dt)
     << "\ntf = " << fmt(s.tf) << "\nb0 = " << vec_toml(s.b0) << "\nv0 = " << vec_toml(s.v0)
     << "\nR0 = " << mat_toml(s.R0) << "\nOmega0 = " << vec_toml(s.Omega0) << "\nstudy = [";
  for (size_t i = 0; i < s.study.size(); ++i)
    os << (i ? ", " : "") << "[" << fmt(s.study[i].dt) << ", " << fmt(s.study[i].tf) << "]";
  os << "]\n\n[trajectory]\n";
  const Reference& r = s.reference;
  switch (r.kind) {
    case TrajectoryKind::helix:
      os << "center = " << vec_toml(r.center) << "\nradius = [" << fmt(r.radius_x) << ", "
         << fmt(r.radius_y) << "]\nomega = " << fmt(r.omega) << "\nclimb = " << fmt(r.climb) << "\n";
      break;
    case TrajectoryKind::hover: os << "point = " << vec_toml(r.point) << "\n"; break;
    case TrajectoryKind::line:
      os << "start = " << vec_toml(r.start) << "\nvelocity = " << vec_toml(r.velocity) << "\n";
      break;
  }
  const Options& o = pb.options;
  os << "\n[options]\nthrust = \"" << to_string(o.thrust) << "\"\ndesired_attitude = \""
     << to_string(o.desired_attitude) << "\"\ncoupling = \"" << to_string(o.coupling)
     << "\"\ncontinuous_torque = \"" << to_string(o.continuous_torque) << "\"\ndesired_rates = \""
     << to_string(o.desired_rates) << "\"\nheading = " << vec_toml(o.heading)
     << "\nmax_position_error = " << fmt(o.max_position_error)
     << "\nmax_angular_velocity = " << fmt(o.max_angular_velocity) << "\n";
  const DiscreteGains& d = pb.discrete;
  os << "\n[discrete]\np = " << fmt(d.p) << "\nP = " << mat_toml(d.P) << "\nbeta = " << fmt(d.beta)
     << "\nkappa = " << fmt(d.kappa) << "\nkl = " << fmt(d.kl) << "\nGamma = " << fmt(d.Gamma)
     << "\nK = " << vec_toml(d.K) << "\nkp = " << fmt(d.kp) << "\n";
  const ContinuousGains& c = pb.continuous;
  os << "\n[continuous]\np = " << fmt(c.p) << "\nPr = " << mat_toml(c.Pr) << "\nkt = " << fmt(c.kt)
     << "\nL = " << mat_toml(c.L) << "\nkp = " << fmt(c.kp) << "\nkr = " << fmt(c.kr)
     << "\nK = " << vec_toml(c.K) << "\n";
  os << dist_toml("force", pb.disturbance.force) << dist_toml("torque", pb.disturbance.torque);
  if (pb.tune.present) {
    const TuneSpec& t = pb.tune;
    os << "\n[tune]\nscheme = \"" << to_string(t.scheme) << "\"\naggregate = \"" << (t.worst_case ? "worst" : "mean")
       << "\"\nparameters = [\n";
    for (const auto& p : t.parameters)
      os << "  { name = \"" << p.name << "\", lower = " << fmt(p.lower) << ", upper = " << fmt(p.upper)
         << ", scale = \"" << (p.log_scale ? "log" : "linear") << "\" },\n";
    const CostWeights& w = t.weights;
    os << "]\n\n[tune.cost]\nposition = " << fmt(w.position) << "\nattitude = " << fmt(w.attitude)
       << "\neffort = " << fmt(w.effort) << "\nsettling = " << fmt(w.settling) << "\nterminal = " << fmt(w.terminal)
       << "\nactuator = " << fmt(w.actuator) << "\nlyapunov = " << fmt(w.lyapunov) << "\nsettle_tol = "
       << fmt(w.settle_tol) << "\nthrust_min = " << fmt(w.thrust_min) << "\nthrust_max = " << fmt(w.thrust_max)
       << "\ntorque_max = " << fmt(w.torque_max) << "\ndivergence_penalty = " << fmt(w.divergence_penalty) << "\n";
    for (const auto& sc : t.scenarios) {
      os << "\n[[tune.scenario]]\ndt = " << fmt(sc.dt) << "\ntf = " << fmt(sc.tf) << "\n";
      if (sc.has_b0) os << "b0 = " << vec_toml(sc.b0) << "\n";
      if (sc.has_v0) os << "v0 = " << vec_toml(sc.v0) << "\n";
      if (sc.has_Omega0) os << "Omega0 = " << vec_toml(sc.Omega0) << "\n";
      if (sc.has_seed) os << "seed = " << sc.seed << "\n";
    }
  }
  const CvodeSettings& cv = pb.cvode;
  os << "\n[cvode]\nrtol = " << fmt(cv.rtol) << "\natol = " << fmt(cv.atol) << "\nmethod = \""
     << to_string(cv.method) << "\"\nmax_steps = " << cv.max_steps << "\nmode = \"" << to_string(cv.mode)
     << "\"\nv_stop = " << fmt(cv.v_stop) << "\n";
  return os.str();
}

void write_file_atomic(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(path + ": cannot write (could not create " + tmp + ")");
    out << text;
    out.flush();
    if (!out) {
      std::remove(tmp.c_str());
      throw std::runtime_error(path + ": write failed");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw std::runtime_error(path + ": cannot rename " + tmp + " into place");
  }
}

}  // namespace ftstune
