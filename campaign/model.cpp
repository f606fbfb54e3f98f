#include "campaign/model.hpp"
#include "src/errors.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>

#include <atomic>
#include <memory>

#include "batch/engine.hpp"
#include "campaign/samplers.hpp"
#include "src/cvode_plant.hpp"
#include "src/rollout.hpp"

namespace ftstune::campaign {
namespace {

std::atomic<std::uint64_t> model_serial{0};

/// One stream of draws per sampled quantity (sample_stream's channel).
enum Channel : std::uint64_t { kGrid = 1, kAttitude, kAngularVelocity, kPosition, kVelocity, kMass, kInertia, kForce, kTorque };

Vec3d draw_vector(const VectorDistribution& d, CounterRng& rng) {
  switch (d.kind) {
    case VectorKind::none: return Vec3d::Zero();
    case VectorKind::box: return uniform_in_box(rng, d.half_width);
    case VectorKind::ball: return uniform_in_ball(rng, d.radius);
    case VectorKind::gaussian: return gaussian3(rng, d.sigma);
  }
  return Vec3d::Zero();
}

/// The sampled disturbance and its values (magnitude, direction, ω, phase, or seed).
Disturbance draw_disturbance(const DisturbanceDistribution& d, CounterRng& rng, std::vector<double>& values) {
  Disturbance out;
  out.kind = d.kind;
  const double magnitude = uniform(rng, d.magnitude[0], d.magnitude[1]);
  values.push_back(magnitude);
  if (d.kind == DisturbanceKind::random) {
    out.bound = magnitude;
    out.seed = rng.next() >> 11;  // 53 bits: exact in the double the record carries
    values.push_back(static_cast<double>(out.seed));
    return out;
  }
  const Vec3d dir = uniform_direction(rng);
  out.vector = magnitude * dir;
  values.insert(values.end(), {dir(0), dir(1), dir(2)});
  if (d.kind == DisturbanceKind::sinusoidal) {
    out.omega = uniform(rng, d.omega[0], d.omega[1]);
    out.phase = uniform(rng, 0.0, 2 * M_PI);
    values.insert(values.end(), {out.omega, out.phase});
  }
  return out;
}

void add_names(std::vector<std::string>& names, const std::string& prefix, std::initializer_list<const char*> parts) {
  for (const char* p : parts) names.push_back(prefix + p);
}

void disturbance_names(const DisturbanceDistribution& d, const std::string& prefix, std::vector<std::string>& names,
                       std::vector<bool>& integer) {
  if (d.kind == DisturbanceKind::none) return;
  names.push_back(prefix + "_magnitude");
  if (d.kind == DisturbanceKind::random) {
    names.push_back(prefix + "_seed");
    integer.resize(names.size(), false);
    integer.back() = true;
    return;
  }
  add_names(names, prefix, {"_dir_x", "_dir_y", "_dir_z"});
  if (d.kind == DisturbanceKind::sinusoidal) add_names(names, prefix, {"_omega", "_phase"});
}

/// The critical points of the Morse function <I − Q, K> on SO(3) (K diagonal, distinct):
/// I and the rotations by π about the body axes.
int nearest_critical_point(const Mat3d& Q) {
  int best = 0;
  double best_angle = attitude_error_angle(Q);
  for (int i = 0; i < 3; ++i) {
    Mat3d C = -Mat3d::Identity();
    C(i, i) = 1;  // the rotation by π about e_i (C = Cᵀ)
    const double a = attitude_error_angle(C * Q);
    if (a < best_angle) best = i + 1, best_angle = a;
  }
  return best;
}

void put(std::string& row, double x) {
  row += ',';
  row += csv_number(x);
}
void put_integer(std::string& row, long long x) {
  row += ',';
  row += std::to_string(x);
}

}  // namespace

std::string csv_number(double x) {
  if (std::isnan(x)) return "NaN";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, res.ptr);
}

const std::vector<std::string>& CampaignModel::figure_names() {
  static const std::vector<std::string> names = {"final_position_error", "final_attitude_error", "settling_time",
                                                 "dV_max", "max_thrust", "max_torque"};
  return names;
}

CampaignModel::CampaignModel(const Problem& base, const CampaignSettings& settings) : base_(base), settings_(settings) {
  const CampaignSettings& s = settings_;
  if (s.grids.empty()) throw ProblemError("campaign.grids must not be empty");
  serial_ = ++model_serial;
  // the draws change the initial state, the vehicle, the disturbances and the grid: what a
  // lane carries of its own; the rollout engine decides where lanes fly (evaluate_group)
  if (s.plant == CampaignPlant::lgvi) {
    try {
      const batch::RolloutEngine engine(s.scheme);  // the kernel evaluate_group's engines will use
      // a long horizon's lane workspace (W rows per step) does not pay: scalar
      const TimeGrid* longest = &s.grids[0];
      for (const TimeGrid& g : s.grids)
        if (base_.on_grid(g).steps() > base_.on_grid(*longest).steps()) longest = &g;
      lane_width_ = engine.flies_in_lanes(base_.on_grid(*longest)) ? engine.lanes() : 0;
    } catch (const UsageError& e) {  // a bad FTSTUNE_SIMD_ISA: flies scalar unless set_lanes(true)
      lane_error_ = e.what();
    }
  }
  if (s.plant == CampaignPlant::cvode) base_.cvode.mode = CvodeMode::sampled;  // what a replay of worst/ uses by default
  double shortest = HUGE_VAL;
  for (const TimeGrid& g : s.grids) shortest = std::min(shortest, g.tf);
  track_by_ = s.criteria.track_by.value_or(shortest);
  // the sampled-value columns
  std::vector<std::string>& n = value_names_;
  if (s.attitude.kind != AttitudeKind::none) add_names(n, "attitude", {"_x", "_y", "_z", "_angle"});
  if (s.angular_velocity.kind != VectorKind::none) add_names(n, "angular_velocity", {"_x", "_y", "_z"});
  if (s.position.kind != VectorKind::none) add_names(n, "position", {"_x", "_y", "_z"});
  if (s.velocity.kind != VectorKind::none) add_names(n, "velocity", {"_x", "_y", "_z"});
  if (s.vehicle.samples_mass()) add_names(n, "", {"mass_factor", "m"});
  if (s.vehicle.samples_inertia()) {
    if (s.vehicle.inertia_mode == InertiaMode::common) n.push_back("inertia_factor");
    else add_names(n, "inertia_factor", {"_x", "_y", "_z"});
  }
  integer_value_.assign(n.size(), false);
  disturbance_names(s.force, "force", n, integer_value_);
  disturbance_names(s.torque, "torque", n, integer_value_);
  if (s.grids.size() > 1) add_names(n, "", {"dt", "tf"});
  integer_value_.resize(n.size(), false);
  // the criteria that are on, in bit order
  auto criterion = [this](const char* name, int& bit) {
    bit = static_cast<int>(criteria_.size());
    criteria_.push_back(name);
  };
  criterion("completed", bit_completed_);
  criterion("tracked", bit_tracked_);
  if (s.criteria.attitude_tolerance > 0) criterion("attitude_to_identity", bit_attitude_);
  if (s.criteria.thrust_max || s.criteria.thrust_min || s.criteria.torque_max) criterion("inputs_within_limits", bit_inputs_);
  if (s.criteria.lyapunov != LyapunovCriterion::off) criterion("no_lyapunov_increase", bit_lyapunov_);
}

std::string CampaignModel::csv_header() const {
  std::string h = "index,seed";
  for (const auto& v : value_names_) h += "," + v;
  h += ",status,failure_step";
  for (const auto& f : figure_names()) {
    h += "," + f;
    if (f == "dV_max") h += ",significant_increments";
  }
  h += ",critical_point";
  for (const auto& c : criteria_) h += "," + c;
  return h + ",pass";
}

CampaignSpec CampaignModel::spec(const std::string& fingerprint, std::vector<Attachment> attachments) const {
  CampaignSpec sp;
  sp.samples = static_cast<std::uint64_t>(settings_.samples);
  sp.seed = settings_.seed;
  sp.block_size = static_cast<std::uint64_t>(settings_.block_size);
  sp.csv_header = csv_header();
  sp.fingerprint = fingerprint;
  sp.summary.criteria = criteria_;
  sp.summary.figures = figure_names();
  sp.summary.confidence = settings_.confidence;
  sp.attachments = std::move(attachments);
  return sp;
}

SampleDraw CampaignModel::draw(std::uint64_t index) const {
  const CampaignSettings& s = settings_;
  SampleDraw d;
  d.index = index;
  d.seed = sample_seed(s.seed, index);
  d.problem = base_;
  Problem& p = d.problem;
  std::vector<double>& v = d.values;
  v.reserve(value_names_.size());
  const TimeGrid* grid = &s.grids[0];
  if (s.grids.size() > 1) {
    CounterRng rng = sample_stream(d.seed, kGrid);
    const auto n = s.grids.size();
    grid = &s.grids[std::min(n - 1, static_cast<std::size_t>(rng.uniform() * static_cast<double>(n)))];
  }
  p.scenario.dt = grid->dt;
  p.scenario.tf = grid->tf;
  if (s.attitude.kind != AttitudeKind::none) {
    CounterRng rng = sample_stream(d.seed, kAttitude);
    Vec3d r;
    Mat3d R;
    if (s.attitude.kind == AttitudeKind::so3) {
      R = quaternion_to_rotation(uniform_quaternion(rng));
      r = so3_log(R);
    } else {
      r = s.attitude.kind == AttitudeKind::ball ? rotation_vector_in_ball(rng, s.attitude.max_angle)
                                                : haar_rotation_within(rng, s.attitude.max_angle);
      R = so3_exp(r);
    }
    p.scenario.R0 = base_.scenario.R0 * R;
    v.insert(v.end(), {r(0), r(1), r(2), r.norm()});
  }
  const ReferenceSample ref0 = base_.scenario.reference.at(0.0);
  auto perturb = [&](const VectorDistribution& dist, Channel channel, Vec3d& target, const Vec3d& reference) {
    if (dist.kind == VectorKind::none) return;
    CounterRng rng = sample_stream(d.seed, channel);
    const Vec3d x = draw_vector(dist, rng);
    target = (dist.origin == Origin::reference ? reference : target) + x;
    v.insert(v.end(), {x(0), x(1), x(2)});
  };
  perturb(s.angular_velocity, kAngularVelocity, p.scenario.Omega0, p.scenario.Omega0);
  perturb(s.position, kPosition, p.scenario.b0, ref0.b);
  perturb(s.velocity, kVelocity, p.scenario.v0, ref0.v);
  const Plant flying = base_.vehicle_plant();
  if (s.vehicle.samples_mass()) {
    CounterRng rng = sample_stream(d.seed, kMass);
    const double factor = uniform(rng, s.vehicle.mass[0], s.vehicle.mass[1]);
    p.vehicle.m = factor * flying.m;
    v.insert(v.end(), {factor, *p.vehicle.m});
  }
  if (s.vehicle.samples_inertia()) {
    CounterRng rng = sample_stream(d.seed, kInertia);
    if (s.vehicle.inertia_mode == InertiaMode::common) {
      const double factor = uniform(rng, s.vehicle.inertia[0], s.vehicle.inertia[1]);
      p.vehicle.J = Mat3d(factor * flying.J);
      v.push_back(factor);
    } else {
      Vec3d factor;
      for (int i = 0; i < 3; ++i) factor(i) = uniform(rng, s.vehicle.inertia[0], s.vehicle.inertia[1]);
      const Vec3d root = factor.cwiseSqrt();
      p.vehicle.J = Mat3d(root.asDiagonal() * flying.J * root.asDiagonal());
      v.insert(v.end(), {factor(0), factor(1), factor(2)});
    }
  }
  if (s.force.kind != DisturbanceKind::none) {
    CounterRng rng = sample_stream(d.seed, kForce);
    p.disturbance.force = draw_disturbance(s.force, rng, v);
  }
  if (s.torque.kind != DisturbanceKind::none) {
    CounterRng rng = sample_stream(d.seed, kTorque);
    p.disturbance.torque = draw_disturbance(s.torque, rng, v);
  }
  if (s.grids.size() > 1) v.insert(v.end(), {grid->dt, grid->tf});
  return d;
}

SampleOutcome CampaignModel::fly(const SampleDraw& d, RolloutWorkspace<double>& ws) const {
  const CampaignSettings& s = settings_;
  const Problem& p = d.problem;
  if (!ws.fits(p)) ws.prepare(p);
  RolloutResult res;
  if (s.plant == CampaignPlant::lgvi) {
    ClosedLoopModel<double> model = closed_loop_model(p, s.scheme);
    model.record_V_ct = false;  // no record reads it (the summary's floors of a discrete run neither)
    res = rollout<double>(model, initial_state<double>(p), ws);
  } else {
    CvodeStats stats;
    res = rollout_cvode(p, s.scheme, CvodeMode::sampled, ws, stats);
  }
  return judge(d, res, ws);
}

SampleOutcome CampaignModel::judge(const SampleDraw& d, const RolloutResult& res, const RolloutWorkspace<double>& ws) const {
  const CampaignSettings& s = settings_;
  const Problem& p = d.problem;
  SampleOutcome o;
  o.summary = summarize(p, s.scheme, res, ws, s.criteria.track_tolerance);
  const RunSummary& sum = o.summary;
  if (res.rows > 0) {
    const StepRecord<double>& last = ws.rows[res.rows - 1];
    o.critical_point = nearest_critical_point(last.Rd.transpose() * last.R);
  }
  auto fail = [&o](int bit, bool failed) {
    if (bit >= 0 && failed) o.fail_bits |= std::uint64_t(1) << bit;
  };
  const Criteria& c = s.criteria;
  fail(bit_completed_, !res.ok());
  fail(bit_tracked_, !(res.ok() && sum.settling_time && *sum.settling_time <= track_by_));
  fail(bit_attitude_, !(res.ok() && sum.final_attitude_error <= c.attitude_tolerance));
  fail(bit_inputs_, (c.thrust_max && !(sum.max_thrust <= *c.thrust_max)) ||
                        (c.thrust_min && !(sum.min_thrust >= *c.thrust_min)) ||
                        (c.torque_max && !(sum.max_torque <= *c.torque_max)));
  const IncrementStats& inc = c.lyapunov == LyapunovCriterion::own ? sum.own : sum.total;
  fail(bit_lyapunov_, inc.significant > 0 || !inc.determined());  // undetermined is not a pass
  return o;
}

exec::Record CampaignModel::record(const SampleDraw& d, const SampleOutcome& o) const {
  const RunSummary& s = o.summary;
  exec::Record r;
  r.fail_bits = o.fail_bits;
  const double settling = s.settling_time ? *s.settling_time : NAN;
  r.figures = {s.final_position_error, s.final_attitude_error, settling, s.total.dV_max, s.max_thrust, s.max_torque};
  std::string& row = r.row;
  row.reserve(32 * (value_names_.size() + 16));
  row = std::to_string(d.index);
  row += ',';
  row += std::to_string(d.seed);
  for (std::size_t i = 0; i < d.values.size(); ++i) {
    if (integer_value_[i]) put_integer(row, static_cast<long long>(d.values[i]));
    else put(row, d.values[i]);
  }
  row += ',';
  row += to_string(s.result.status);
  put_integer(row, s.result.step);
  put(row, s.final_position_error);
  put(row, s.final_attitude_error);
  put(row, settling);
  put(row, s.total.dV_max);
  put_integer(row, s.total.significant);
  put(row, s.max_thrust);
  put(row, s.max_torque);
  put_integer(row, o.critical_point);
  for (std::size_t c = 0; c < criteria_.size(); ++c) row += (o.fail_bits >> c) & 1 ? ",0" : ",1";
  row += o.fail_bits ? ",0" : ",1";
  return r;
}

namespace {
// this thread's workspaces, one per grid (prepared once: a workspace samples the reference)
thread_local std::vector<RolloutWorkspace<double>> workspaces;
}  // namespace

std::size_t CampaignModel::grid_slot(const Problem& p) const {
  std::size_t slot = 0;
  while (slot < settings_.grids.size() &&
         !(settings_.grids[slot].dt == p.scenario.dt && settings_.grids[slot].tf == p.scenario.tf))
    ++slot;
  return slot;
}

exec::Record CampaignModel::evaluate(std::uint64_t index) const {
  const SampleDraw d = draw(index);
  const std::size_t slot = grid_slot(d.problem);
  if (workspaces.size() <= slot) workspaces.resize(slot + 1);
  return record(d, fly(d, workspaces[slot]));
}

int CampaignModel::group_width() const { return lanes_on_ && lane_error_.empty() ? lane_width_ : 0; }

void CampaignModel::set_lanes(bool on) {
  lanes_on_ = on;
  if (on && !lane_error_.empty())
    throw UsageError(lane_error_ + " (or fly without the SIMD lanes: --no-simd, Python simd=False)");
}

void CampaignModel::evaluate_group(std::uint64_t begin, std::uint64_t n, exec::Record* out) const {
  if (group_width() == 0) {
    for (std::uint64_t j = 0; j < n; ++j) out[j] = evaluate(begin + j);
    return;
  }
  // this thread's engine for this model (its lane runners hold the grids' references)
  thread_local std::uint64_t engine_of = 0;
  thread_local std::unique_ptr<batch::RolloutEngine> engine;
  if (!engine || engine_of != serial_) {
    batch::EngineOptions opt;
    opt.batch.record_V_ct = false;  // as fly()
    engine = std::make_unique<batch::RolloutEngine>(settings_.scheme, opt);
    engine_of = serial_;
  }
  std::vector<SampleDraw> draws(static_cast<std::size_t>(n));
  std::vector<const Problem*> runs(draws.size());
  for (std::size_t j = 0; j < draws.size(); ++j) {
    draws[j] = draw(begin + j);
    runs[j] = &draws[j].problem;
  }
  engine->fly(runs.data(), runs.size(), [&](std::size_t j, const RolloutResult& res, const RolloutWorkspace<double>& ws) {
    out[j] = record(draws[j], judge(draws[j], res, ws));
  });
}

}  // namespace ftstune::campaign
