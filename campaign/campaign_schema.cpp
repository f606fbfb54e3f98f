// [campaign] and its sub-tables, each key described once (the loader, --set, the TOML and
// JSON writers and the README's key table follow from this).
#include <algorithm>
#include <cmath>

#include "campaign/settings.hpp"
#include "src/problem_io.hpp"

namespace ftstune::campaign {
namespace {

/// The largest spread a campaign samples (a half-width, radius, standard deviation, magnitude
/// or factor): 1e6. Beyond it no vehicle flies, and the norms the campaign bins its failures
/// by overflow (a 1e308 half-width gives |b0| = inf and NaN quantiles).
constexpr double kMaxSpread = 1e6;
const std::string kSpreadRule = "<= 1e6 (a flight envelope, and norms that stay finite)";

/// A [lo, hi] range key with lo <= hi <= kMaxSpread and `lo_rule` on lo (e.g. "> 0").
Key range_key(const std::string& name, std::array<double, 2>& ref, const NumberRule& lo_rule, const std::string& unit,
              const std::string& help) {
  Key k = custom_key(name, ValueType::pair, unit, "[lo, hi], lo " + lo_rule.text + ", lo <= hi <= 1e6", help);
  k.shape = "[lo, hi]";
  k.get = [&ref] { return KeyValue(ref); };
  k.set = [&ref, lo_rule](const KeyValue& v) {
    const auto& p = std::get<std::array<double, 2>>(v);
    if (!lo_rule.ok(p[0])) return "lo " + rule_message(lo_rule.text, p[0]);
    if (!(p[1] >= p[0])) return "must have lo <= hi (got [" + short_number(p[0]) + ", " + short_number(p[1]) + "])";
    if (!(std::fabs(p[0]) <= kMaxSpread && std::fabs(p[1]) <= kMaxSpread))
      return "must have |lo|, |hi| " + kSpreadRule + " (got [" + short_number(p[0]) + ", " + short_number(p[1]) + "])";
    ref = p;
    return std::string();
  };
  return k;
}

std::string non_negative(const Vec3d& v) {
  if (!(v.array() >= 0).all()) return "must be >= 0 on every axis";
  if (!(v.array() <= kMaxSpread).all()) return "must be " + kSpreadRule + " on every axis";
  return "";
}
NumberRule spread() {
  return {">= 0 and <= 1e6", [](double x) { return x >= 0 && x <= kMaxSpread; }};
}

Section attitude_section(AttitudeDistribution& a) {
  return {"campaign.attitude",
          "the initial attitude error: R0 = scenario.R0 exp(r^)",
          {choice_key("kind", a.kind,
                      "none; ball: r uniform in |r| <= max_angle; haar: Haar measure of SO(3) within max_angle; so3: "
                      "all of SO(3)"),
           number_key("max_angle", a.max_angle, left_open_interval(0, M_PI, "max_angle"), "rad",
                      "the largest rotation angle (ball, haar)")}};
}

Section vector_section(VectorDistribution& d, const std::string& name, const std::string& unit, const std::string& what,
                       bool has_origin) {
  std::vector<Key> keys = {
      choice_key("kind", d.kind, "none; box: uniform in [-half_width, half_width); ball: uniform in |x| <= radius; "
                                 "gaussian: N(0, diag(std)^2)"),
      vec3_key("half_width", d.half_width, unit, "3 numbers in [0, 1e6]", "box: half-widths per axis", non_negative),
      number_key("radius", d.radius, spread(), unit, "ball: radius"),
      vec3_key("std", d.sigma, unit, "3 numbers in [0, 1e6]", "gaussian: standard deviations per axis", non_negative)};
  if (has_origin)
    keys.push_back(choice_key("origin", d.origin, "the perturbation is added to the scenario's value or to the "
                                                  "reference's at t = 0 (b_d(0), v_d(0))"));
  return {"campaign." + name, what, keys};
}

Section vehicle_section(VehicleDistribution& v) {
  return {"campaign.vehicle",
          "the vehicle's mass and inertia, relative to [vehicle] (else [plant])",
          {range_key("mass", v.mass, greater_than(0), "", "factor of the mass, uniform in [lo, hi] ([1, 1]: not sampled)"),
           range_key("inertia", v.inertia, greater_than(0), "",
                     "factor of the inertia, uniform in [lo, hi] ([1, 1]: not sampled)"),
           choice_key("inertia_mode", v.inertia_mode,
                      "common: J' = s J; per_axis: J' = D J D, D = diag(sqrt(s_i)), one factor per body axis")}};
}

Section disturbance_section(DisturbanceDistribution& d, const std::string& name, const std::string& unit,
                            const std::string& what) {
  Section s{"campaign.disturbance." + name,
            what,
            {choice_key("kind", d.kind,
                        "none: the problem's; constant: magnitude along a uniform direction; sinusoidal: that times "
                        "sin(omega t + phase), phase uniform; random: |d_k| <= magnitude, a drawn seed"),
             range_key("magnitude", d.magnitude, at_least(0), unit, "magnitude (bound), uniform in [lo, hi]"),
             range_key("omega", d.omega, any_number(), "rad/s", "sinusoidal: angular frequency, uniform in [lo, hi]")}};
  return s;
}

Section criteria_section(Criteria& c, const std::vector<TimeGrid>& grids) {
  Key track_by = optional_number_key("track_by", c.track_by, positive(), "s", "the shortest horizon",
                                     "... from this time on (at most every grid's tf)");
  Section s{"campaign.criteria",
            "what a sample must do to pass (a sample passes when it meets every criterion that is on)",
            {number_key("track_tolerance", c.track_tolerance, positive(), "m",
                        "tracked: the run completes and |b - b_d| stays below this ..."),
             track_by,
             number_key("attitude_tolerance", c.attitude_tolerance, at_least(0), "rad",
                        "attitude converged to I: the final attitude error (96) is at most this, i.e. Q = Rd^T R ends "
                        "at I, not at another critical point (0: not checked)"),
             optional_number_key("thrust_max", c.thrust_max, any_number(), "N", "none",
                                 "input limits: the commanded thrust stays at or below this"),
             optional_number_key("thrust_min", c.thrust_min, any_number(), "N", "none", "... and at or above this"),
             optional_number_key("torque_max", c.torque_max, positive(), "N m", "none", "... and |tau| at or below this"),
             choice_key("lyapunov", c.lyapunov,
                        "no significant increase of V (97) (total), of the scheme's own V (own), or not checked (off)")}};
  s.finish = [&c, &grids]() -> std::optional<KeyError> {
    if (c.thrust_min && c.thrust_max && !(*c.thrust_max > *c.thrust_min))
      return KeyError{"thrust_max", "must be > thrust_min (got " + short_number(*c.thrust_max) + ")"};
    double shortest = HUGE_VAL;
    for (const TimeGrid& g : grids) shortest = std::min(shortest, g.tf);
    if (c.track_by && !(*c.track_by <= shortest))
      return KeyError{"track_by", "must be <= the shortest horizon of campaign.grids (" + short_number(shortest) +
                                      " s; got " + short_number(*c.track_by) + ")"};
    return std::nullopt;
  };
  return s;
}

}  // namespace

Section campaign_section(CampaignSettings& c, const Problem& pb) {
  Key grids = custom_key("grids", ValueType::grid_list, "s", "list of [dt, tf], each as scenario.dt, scenario.tf",
                         "the (dt, T) each sample flies, drawn uniformly");
  grids.default_text = "[[scenario.dt, scenario.tf]]";
  grids.get = [&c] { return KeyValue(c.grids); };
  grids.set = [&c, &pb](const KeyValue& v) {
    const auto& list = std::get<std::vector<TimeGrid>>(v);
    for (const TimeGrid& g : list)
      if (auto e = check_time_grid(g.dt, g.tf, pb.scenario.max_steps))
        return "entry [" + short_number(g.dt) + ", " + short_number(g.tf) + "]: " + (e->key == "dt" ? "dt " : "") +
               e->message;
    c.grids = list;
    return std::string();
  };
  grids.absent = [&c, &pb] { c.grids = {pb.grid()}; };
  Section disturbance{"campaign.disturbance", "sampled disturbances", {}, {}};
  disturbance.children = {
      disturbance_section(c.force, "force", "N", "the force phi_D (inertial frame)"),
      disturbance_section(c.torque, "torque", "N m", "the torque tau_D (body frame)")};
  Section s{"campaign",
            "a Monte Carlo verification campaign (ftstune campaign)",
            {integer_key("samples", c.samples, 1, "", "number of samples (--samples)"),
             seed_key("seed", c.seed, "campaign seed: sample i draws from (seed, i) alone (--seed)"),
             choice_key("scheme", c.scheme, "the scheme flown"),
             choice_key("plant", c.plant, "lgvi (the model, eq 15) or cvode (the continuous plant, sampled-data)"),
             grids,
             integer_key("block_size", c.block_size, 1, "",
                         "samples per durable block: the unit of resume and of --shard (block B is shard B mod N's)"),
             number_key("confidence", c.confidence, open_interval(0, 1, "confidence"), "",
                        "two-sided level of the Clopper-Pearson intervals"),
             integer_key("worst", c.worst, 0, "", "the worst samples written to worst/ as problem files"),
             choice_key("worst_by", c.worst_by, "what ranks them (failing samples first; NaN is worst)"),
             optional_number_key("max_failure_probability", c.max_failure_probability,
                                 open_interval(0, 1, "max_failure_probability"), "", "none",
                                 "the claim checked: the upper confidence bound of the failure probability is at "
                                 "most this")},
            {attitude_section(c.attitude),
             vector_section(c.angular_velocity, "angular_velocity", "rad/s",
                            "the initial angular velocity: Omega0 = scenario.Omega0 + x", false),
             vector_section(c.position, "position", "m", "the initial position: b0 = b0 (or b_d(0)) + x", true),
             vector_section(c.velocity, "velocity", "m/s", "the initial velocity: v0 = v0 (or v_d(0)) + x", true),
             vehicle_section(c.vehicle), disturbance, criteria_section(c.criteria, c.grids)}};
  return s;
}

std::optional<CampaignSettings> read_campaign(const ProblemDocument& doc, const Problem& pb) {
  if (!doc.has("campaign")) return std::nullopt;
  CampaignSettings c;
  c.grids = {pb.grid()};
  Section s = campaign_section(c, pb);
  doc.read(s);
  return c;
}

}  // namespace ftstune::campaign
