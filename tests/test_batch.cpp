// The batch rollout (batch/): every lane equals the scalar rollout of the same sample, bit for
// bit (BatchMath::exact), on every kernel this CPU runs, including lanes that fail at different
// steps and for different reasons, with every feature of the scalar rollout (both schemes,
// sensor noise, actuator saturation, lag and delay); what a runner cannot fly is refused.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "batch/batch_rollout.hpp"
#include "batch/engine.hpp"
#include "src/angle_core.hpp"
#include "src/pow_core.hpp"
#include "src/rollout.hpp"
#include "tests/test_util.hpp"

using namespace ftstune;
using namespace ftstune::batch;

namespace {

struct Sample {
  RigidBodyState<double> x0;
  DiscreteGains g;
};

bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0 || (std::isnan(a) && std::isnan(b)); }
template <class M>
long differing(const M& a, const M& b) {
  long n = 0;
  for (Eigen::Index i = 0; i < a.size(); ++i) n += !same(a(i), b(i));
  return n;
}

/// Number of differing values between the batch lane's rows and the scalar rollout's.
long compare_rows(const StepRecord<double>& a, const StepRecord<double>& b, bool state_only) {
  long n = differing(a.b, b.b) + differing(a.v, b.v) + differing(a.R, b.R) + differing(a.Omega, b.Omega);
  n += differing(a.bd, b.bd) + differing(a.vd, b.vd);  // the reference, in every row
  n += a.k != b.k || a.t != b.t;
  if (state_only) return n;
  n += a.clipped != b.clipped;
  n += differing(a.phi, b.phi) + differing(a.tau, b.tau) + differing(a.Rd, b.Rd) + differing(a.Omegad, b.Omegad) +
       differing(a.omega, b.omega) + differing(a.psi, b.psi) + differing(a.l, b.l) + differing(a.tau_applied, b.tau_applied);
  for (auto [x, y] : {std::pair{a.f, b.f}, {a.Phi, b.Phi}, {a.V_pos, b.V_pos}, {a.V_l, b.V_l}, {a.V_psi, b.V_psi},
                      {a.V_morse, b.V_morse}, {a.V_ct, b.V_ct}, {a.att_err, b.att_err}, {a.f_applied, b.f_applied}})
    n += !same(x, y);
  return n;
}

struct Tally {
  long ok = 0, failed = 0;
  std::vector<long> fail_steps;
};

/// Runs the samples through the batch (lanes at a time) and one by one through rollout();
/// requires identical results and rows.
Tally check_against_scalar(const Problem& pb, const std::vector<Sample>& samples, const BatchOptions& opt,
                           Scheme scheme = Scheme::discrete) {
  auto runner = make_batch_runner(pb, scheme, opt);
  const int W = runner->lanes();
  RolloutWorkspace<double> ws;
  ws.prepare(pb);
  std::vector<StepRecord<double>> rows(static_cast<size_t>(pb.steps() + 1));
  std::vector<RigidBodyState<double>> x0(static_cast<size_t>(W));
  std::vector<DiscreteGains> gains(static_cast<size_t>(W));
  std::vector<RolloutResult> res(static_cast<size_t>(W));
  Tally t;
  for (size_t first = 0; first < samples.size(); first += static_cast<size_t>(W)) {
    const int count = static_cast<int>(std::min<size_t>(static_cast<size_t>(W), samples.size() - first));
    for (int i = 0; i < count; ++i) {
      x0[static_cast<size_t>(i)] = samples[first + static_cast<size_t>(i)].x0;
      gains[static_cast<size_t>(i)] = samples[first + static_cast<size_t>(i)].g;
    }
    runner->run(x0.data(), gains.data(), count, res.data());
    for (int i = 0; i < count; ++i) {
      const Sample& s = samples[first + static_cast<size_t>(i)];
      const RolloutResult r = rollout<double>(closed_loop_model<double>(pb, scheme, pb.plant, s.g, pb.continuous),
                                              s.x0, ws, opt.reuse_predictions);
      const RolloutResult& b = res[static_cast<size_t>(i)];
      INFO("isa " << to_string(runner->isa()) << " sample " << first + static_cast<size_t>(i) << ": scalar "
                  << to_string(r.status) << " '" << r.status.message() << "' step " << r.step << ", batch "
                  << to_string(b.status) << " '" << b.status.message() << "' step " << b.step);
      REQUIRE(b.status.code == r.status.code);
      REQUIRE(b.status.message() == r.status.message());
      REQUIRE(b.step == r.step);
      REQUIRE(b.rows == r.rows);
      REQUIRE(b.state_rows == r.state_rows);
      runner->copy_rows(i, 0, r.state_rows, rows.data());
      long diff = 0;
      for (long k = 0; k < r.state_rows; ++k) diff += compare_rows(rows[static_cast<size_t>(k)], ws.rows[static_cast<size_t>(k)], k >= r.rows);
      CHECK(diff == 0);
      if (r.ok()) ++t.ok;
      else {
        ++t.failed;
        t.fail_steps.push_back(r.step);
      }
    }
  }
  return t;
}

std::vector<Sample> varied_samples(const Problem& pb, int n, std::uint64_t seed, double spread) {
  test::Rng rng{seed};
  std::vector<Sample> out;
  for (int i = 0; i < n; ++i) {
    Sample s;
    s.x0 = initial_state<double>(pb);
    s.x0.b += rng.vec(spread);
    s.x0.v += rng.vec(spread);
    s.x0.R = s.x0.R * so3_exp(rng.vec(0.8));
    s.x0.Omega += rng.vec(0.5);
    s.g = pb.discrete;
    s.g.p = rng.uniform(1.1, 1.6);
    s.g.kl = rng.uniform(0.01, 0.8);
    s.g.beta = rng.uniform(0.005, 0.05);
    s.g.kappa = rng.uniform(0.005, 0.05);
    s.g.Gamma = rng.uniform(0.05, 0.3);
    out.push_back(s);
  }
  return out;
}

std::vector<std::string> isas() {
  std::vector<std::string> out;
  for (Isa i : available_isas()) out.push_back(to_string(i));
  return out;
}

}  // namespace

TEST_CASE("batch: every lane is bitwise the scalar rollout, varied gains and initial states", "[batch]") {
  REQUIRE(!isas().empty());
  Problem pb;
  const std::vector<Sample> samples = varied_samples(pb, 20, 11, 0.5);
  for (const std::string& isa : isas()) {
    BatchOptions opt;
    opt.isa = isa;
    const Tally t = check_against_scalar(pb, samples, opt);
    CHECK(t.ok + t.failed == 20);
  }
}

TEST_CASE("batch: lanes failing at different steps and for different reasons, per lane", "[batch]") {
  Problem pb;
  pb.options.max_position_error = 1.0;  // lanes with large errors leave the bounds at their own step
  std::vector<Sample> samples = varied_samples(pb, 14, 5, 0.9);
  Sample singular;  // b̃_0 = 0 with ṽ_0 ≠ 0: the position law (37) is singular at step 0
  singular.x0 = initial_state<double>(pb);
  singular.x0.b = pb.scenario.reference.at(0).b;
  singular.x0.v = Vec3d(0.3, 0.0, 0.0);
  singular.g = pb.discrete;
  samples.insert(samples.begin() + 1, singular);
  Sample outside = samples[0];  // outside the bounds at t = 0
  outside.x0.b += Vec3d(5, 0, 0);
  samples.insert(samples.begin() + 3, outside);
  Sample fast_spin = samples[0];  // leaves max_angular_velocity
  fast_spin.x0.Omega = Vec3d(0, 0, 0.99 * pb.options.max_angular_velocity);
  samples.insert(samples.begin() + 5, fast_spin);
  for (const std::string& isa : isas()) {
    BatchOptions opt;
    opt.isa = isa;
    const Tally t = check_against_scalar(pb, samples, opt);
    CHECK(t.ok >= 1);
    CHECK(t.failed >= 3);
    std::vector<long> steps = t.fail_steps;
    std::sort(steps.begin(), steps.end());
    steps.erase(std::unique(steps.begin(), steps.end()), steps.end());
    CHECK(steps.size() >= 3);  // really different steps
  }
}

TEST_CASE("batch: lagged desired attitude, disturbance, fully actuated, no reuse", "[batch]") {
  Problem pb;
  pb.options.desired_attitude = DesiredAttitudeMode::lagged;
  pb.disturbance.force.kind = DisturbanceKind::sinusoidal;
  pb.disturbance.force.vector = Vec3d(0.5, -0.2, 0.1);
  pb.disturbance.force.omega = 3.0;
  pb.disturbance.torque.kind = DisturbanceKind::random;
  pb.disturbance.torque.bound = 0.05;
  pb.disturbance.torque.seed = 7;
  pb.scenario.tf = 2.0;
  const std::vector<Sample> samples = varied_samples(pb, 9, 3, 0.3);
  Problem fa;
  fa.options.coupling = Coupling::fully_actuated;
  fa.options.thrust = ThrustMode::projection;
  fa.scenario.tf = 2.0;
  for (const std::string& isa : isas()) {  // every kernel, not only $FTSTUNE_SIMD_ISA's or the best
    BatchOptions opt;
    opt.isa = isa;
    check_against_scalar(pb, samples, opt);
    opt.reuse_predictions = false;
    check_against_scalar(fa, varied_samples(fa, 9, 4, 0.3), opt);
  }
}

TEST_CASE("batch: fast math stays within 1e-6 m of the scalar trajectory on the paper problem", "[batch]") {
  Problem pb;
  BatchOptions opt;
  opt.math = BatchMath::fast;
  auto runner = make_batch_runner(pb, Scheme::discrete, opt);
  const std::vector<Sample> samples = varied_samples(pb, runner->lanes(), 9, 0.1);
  std::vector<RigidBodyState<double>> x0;
  std::vector<DiscreteGains> g;
  for (const Sample& s : samples) {
    x0.push_back(s.x0);
    g.push_back(pb.discrete);
  }
  std::vector<RolloutResult> res(samples.size());
  runner->run(x0.data(), g.data(), runner->lanes(), res.data());
  RolloutWorkspace<double> ws;
  ws.prepare(pb);
  std::vector<StepRecord<double>> rows(static_cast<size_t>(pb.steps() + 1));
  double worst = 0;
  for (int i = 0; i < runner->lanes(); ++i) {
    const RolloutResult r = rollout<double>(closed_loop_model(pb, Scheme::discrete), x0[static_cast<size_t>(i)], ws);
    REQUIRE(r.ok());
    REQUIRE(res[static_cast<size_t>(i)].ok());
    runner->copy_rows(i, 0, r.rows, rows.data());
    for (long k = 0; k < r.rows; ++k)
      worst = std::max(worst, (rows[static_cast<size_t>(k)].b - ws.rows[static_cast<size_t>(k)].b).norm());
  }
  CHECK(worst < 1e-6);
  CHECK(worst > 0);  // not the exact path by accident
}

TEST_CASE("batch: sensor noise, actuator saturation, lag and delay, each lane bitwise its scalar rollout", "[batch]") {
  Problem pb;
  pb.scenario.tf = 2.0;
  pb.discrete.kl = 0.5;
  pb.sensor.position = 2e-3;
  pb.sensor.velocity = 1e-3;
  pb.sensor.attitude = 3e-3;
  pb.sensor.angular_velocity = 2e-3;
  pb.sensor.seed = 17;
  pb.vehicle.actuators.motor_tau = 0.03;
  pb.vehicle.actuators.delay_steps = 2;
  pb.vehicle.actuators.thrust_min = 2.0;
  pb.vehicle.actuators.thrust_max = 12.0;
  pb.vehicle.actuators.torque_max = Vec3d(0.4, 0.4, 0.2);
  Problem fa = pb;  // the fully actuated diagnostic saturates |phi|; lagged desired attitude
  fa.options.coupling = Coupling::fully_actuated;
  fa.options.desired_attitude = DesiredAttitudeMode::lagged;
  fa.vehicle.actuators.delay_steps = 0;
  Problem lag_only = pb;  // lag and delay, no saturation, no sensors
  lag_only.sensor = SensorNoise{};
  lag_only.vehicle.actuators.thrust_min.reset();
  lag_only.vehicle.actuators.thrust_max.reset();
  lag_only.vehicle.actuators.torque_max.reset();
  for (const std::string& isa : isas()) {
    BatchOptions opt;
    opt.isa = isa;
    const Tally t = check_against_scalar(pb, varied_samples(pb, 11, 31, 0.3), opt);
    CHECK(t.ok >= 1);
    check_against_scalar(fa, varied_samples(fa, 9, 32, 0.3), opt);
    opt.reuse_predictions = false;
    check_against_scalar(lag_only, varied_samples(lag_only, 9, 33, 0.3), opt);
  }
  // the features are on: the rows differ from those of the same problem without them
  RolloutWorkspace<double> with, without;
  with.prepare(pb);
  Problem plain = pb;
  plain.sensor = SensorNoise{};
  plain.vehicle.actuators = ActuatorLimits{};
  without.prepare(plain);
  REQUIRE(rollout(pb, Scheme::discrete, with).rows > 10);
  REQUIRE(rollout(plain, Scheme::discrete, without).rows > 10);
  long clipped = 0;
  for (long k = 0; k < 10; ++k) clipped += with.rows[static_cast<size_t>(k)].clipped;
  CHECK(clipped > 0);
  CHECK(with.rows[5].b != without.rows[5].b);
}

TEST_CASE("batch: the continuous scheme in lanes, each lane bitwise its scalar rollout", "[batch]") {
  Problem pb;
  pb.scenario.tf = 2.0;
  Problem backward = pb;  // backward differences for the rates, the literal (90), sensors and a lag
  backward.options.desired_rates = DesiredRates::backward;
  backward.options.continuous_torque = ContinuousTorque::literal;
  backward.sensor.attitude = 2e-3;
  backward.sensor.seed = 3;
  backward.vehicle.actuators.motor_tau = 0.02;
  backward.vehicle.actuators.delay_steps = 1;
  Problem singular = pb;  // b̃_0 = 0 with ṽ_0 ≠ 0: the continuous position law (91) is singular at t = 0
  for (const std::string& isa : isas()) {
    BatchOptions opt;
    opt.isa = isa;
    const Tally t = check_against_scalar(pb, varied_samples(pb, 9, 41, 0.4), opt, Scheme::continuous);
    CHECK(t.ok >= 1);
    check_against_scalar(backward, varied_samples(backward, 9, 42, 0.4), opt, Scheme::continuous);
    std::vector<Sample> mixed = varied_samples(singular, 5, 43, 0.3);
    mixed[1].x0.b = singular.scenario.reference.at(0).b;
    mixed[1].x0.v = Vec3d(0.3, 0, 0);
    const Tally m = check_against_scalar(singular, mixed, opt, Scheme::continuous);
    CHECK(m.failed >= 1);
  }
}

TEST_CASE("batch: what a runner cannot fly is refused", "[batch]") {
  Problem pb;
  BatchOptions opt;
  opt.isa = "neon";
  CHECK_THROWS_WITH(make_batch_runner(pb, Scheme::discrete, opt), Catch::Contains("expected sse2, avx2 or avx512"));
  auto r = make_batch_runner(pb, Scheme::discrete);
  std::vector<RolloutResult> res(1);
  RigidBodyState<double> x0 = initial_state<double>(pb);
  CHECK_THROWS_AS(r->run(&x0, nullptr, r->lanes() + 1, res.data()), std::logic_error);
  // a problem of another family: sensing, the actuators' delay, the options
  Problem other = pb;
  const Problem* po = &other;
  other.sensor.position = 1e-3;
  CHECK_THROWS_WITH(r->run_problems(&po, 1, res.data()), Catch::Contains("sensor"));
  other = pb;
  other.vehicle.actuators.delay_steps = 2;
  CHECK_THROWS_WITH(r->run_problems(&po, 1, res.data()), Catch::Contains("delay"));
  other = pb;
  other.options.thrust = ThrustMode::projection;
  CHECK_THROWS_WITH(r->run_problems(&po, 1, res.data()), Catch::Contains("[options]"));
  CHECK(lane_family_mismatch(pb, pb).empty());
}

TEST_CASE("batch: run_problems, each lane its own vehicle, model, gains, disturbances and actuators, bitwise its scalar "
          "rollout",
          "[batch]") {
  Problem base;
  base.scenario.tf = 1.5;
  test::Rng rng{21};
  std::vector<Problem> pbs;
  for (int i = 0; i < 19; ++i) {
    Problem p = base;
    p.scenario.b0 += rng.vec(0.3);
    p.scenario.R0 = so3_exp(rng.vec(0.6));
    p.scenario.Omega0 = rng.vec(0.3);
    if (i % 2) p.vehicle.m = base.plant.m * rng.uniform(0.9, 1.1);                      // the vehicle that flies
    if (i % 3) p.vehicle.J = Mat3d(Vec3d(rng.uniform(0.9, 1.1), 1.0, rng.uniform(0.9, 1.1)).asDiagonal() * base.plant.J);
    if (i % 5 == 4) p.plant.m = base.plant.m * 1.05;                                    // the model the laws use
    p.discrete.kl = rng.uniform(0.2, 1.0);
    p.continuous.kt = rng.uniform(0.5, 1.0);                                            // V_ct's gain
    if (i % 3 == 1) p.vehicle.actuators.motor_tau = rng.uniform(0.01, 0.05);          // a lag in some lanes
    if (i % 4 == 2) p.vehicle.actuators.thrust_max = rng.uniform(9.0, 14.0);          // saturation in others
    if (i % 5 == 3) p.vehicle.actuators.torque_max = Vec3d(0.5, 0.3, rng.uniform(0.05, 0.2));
    switch (i % 4) {
      case 0: break;  // none
      case 1:
        p.disturbance.force.kind = DisturbanceKind::constant;
        p.disturbance.force.vector = rng.vec(0.5);
        break;
      case 2:
        p.disturbance.force.kind = DisturbanceKind::sinusoidal;
        p.disturbance.force.vector = rng.vec(0.5);
        p.disturbance.force.omega = rng.uniform(1, 5);
        p.disturbance.torque.kind = DisturbanceKind::constant;
        p.disturbance.torque.vector = rng.vec(0.01);
        break;
      default:
        p.disturbance.torque.kind = DisturbanceKind::random;
        p.disturbance.torque.bound = 0.02;
        p.disturbance.torque.seed = static_cast<std::uint64_t>(i);
    }
    pbs.push_back(p);
  }
  pbs[7].scenario.b0 += Vec3d(2 * base.options.max_position_error, 0, 0);  // outside the bounds at t = 0
  for (const std::string& isa : isas()) {
    BatchOptions opt;
    opt.isa = isa;
    auto runner = make_batch_runner(base, Scheme::discrete, opt);
    const int W = runner->lanes();
    RolloutWorkspace<double> ws;
    ws.prepare(base);
    std::vector<StepRecord<double>> rows(static_cast<size_t>(base.steps() + 1));
    std::vector<RolloutResult> res(static_cast<size_t>(W));
    long ok = 0, failed = 0;
    for (size_t first = 0; first < pbs.size(); first += static_cast<size_t>(W)) {
      const int count = static_cast<int>(std::min<size_t>(static_cast<size_t>(W), pbs.size() - first));
      std::vector<const Problem*> ptr;
      for (int i = 0; i < count; ++i) ptr.push_back(&pbs[first + static_cast<size_t>(i)]);
      runner->run_problems(ptr.data(), count, res.data());
      for (int i = 0; i < count; ++i) {
        const RolloutResult r = rollout(*ptr[static_cast<size_t>(i)], Scheme::discrete, ws);
        const RolloutResult& b = res[static_cast<size_t>(i)];
        INFO("isa " << isa << " problem " << first + static_cast<size_t>(i) << ": scalar '" << r.status.message()
                    << "' step " << r.step << ", batch '" << b.status.message() << "' step " << b.step);
        REQUIRE(b.status.code == r.status.code);
        REQUIRE(b.status.message() == r.status.message());
        REQUIRE(b.step == r.step);
        REQUIRE(b.state_rows == r.state_rows);
        runner->copy_rows(i, 0, r.state_rows, rows.data());
        long diff = 0;
        for (long k = 0; k < r.state_rows; ++k)
          diff += compare_rows(rows[static_cast<size_t>(k)], ws.rows[static_cast<size_t>(k)], k >= r.rows);
        CHECK(diff == 0);
        (r.ok() ? ok : failed) += 1;
      }
    }
    CHECK(ok >= 15);
    CHECK(failed >= 1);
    // run() afterwards flies the runner's own problem again (plant, vehicle, disturbance reset)
    const RigidBodyState<double> x0 = initial_state<double>(base);
    runner->run(&x0, nullptr, 1, res.data());
    const RolloutResult r = rollout(base, Scheme::discrete, ws);
    REQUIRE(res[0].ok());
    REQUIRE(r.ok());
    runner->copy_rows(0, 0, r.rows, rows.data());
    long diff = 0;
    for (long k = 0; k < r.rows; ++k) diff += compare_rows(rows[static_cast<size_t>(k)], ws.rows[static_cast<size_t>(k)], false);
    CHECK(diff == 0);
    // another time grid, or what the batch cannot fly, is refused
    Problem other = base;
    other.scenario.dt = 0.02;
    const Problem* po = &other;
    CHECK_THROWS_WITH(runner->run_problems(&po, 1, res.data()), Catch::Contains("time grid"));
    other = base;
    other.scenario.reference.omega = 2.0;
    CHECK_THROWS_WITH(runner->run_problems(&po, 1, res.data()), Catch::Contains("reference"));
    // every lane at once (copy_all_rows) is each lane's copy_rows
    runner->run_problems(std::vector<const Problem*>{&pbs[0], &pbs[1]}.data(), 2, res.data());
    std::vector<std::vector<StepRecord<double>>> all(static_cast<size_t>(W), rows);
    std::vector<StepRecord<double>*> outs;
    for (auto& a : all) outs.push_back(a.data());
    runner->copy_all_rows(0, res[0].state_rows, outs.data());
    for (int i = 0; i < 2; ++i) {
      runner->copy_rows(i, 0, res[0].state_rows, rows.data());
      long d = 0;
      for (long k = 0; k < res[0].state_rows; ++k) d += compare_rows(all[static_cast<size_t>(i)][static_cast<size_t>(k)], rows[static_cast<size_t>(k)], false);
      CHECK(d == 0);
    }
  }
}

TEST_CASE("batch: the exact lanes' pow is bitwise the scalar pow_pos, on every kernel, inside and outside its domain",
          "[batch]") {
  std::mt19937_64 gen(11);
  std::uniform_real_distribution<double> log_x(-75, 25), unit(0, 1);
  std::vector<double> x, y;
  for (int i = 0; i < 20000; ++i) {
    x.push_back(std::exp(log_x(gen)));
    y.push_back(unit(gen));
  }
  // lanes that leave the table path (std::pow) beside lanes that take it, and a ragged tail
  const double inf = std::numeric_limits<double>::infinity();
  for (double s : {0.0, 1e-310, 4.9e-324, inf, std::nan(""), 1e300, -2.0}) {
    x.push_back(s);
    y.push_back(s == 1e300 ? 3.0 : 0.5);  // 1e300^3 overflows
  }
  x.push_back(0.37);
  y.push_back(0.3);
  for (Isa isa : available_isas()) {
    std::vector<double> out(x.size());
    lane_pow(isa, x.data(), y.data(), out.data(), static_cast<long>(x.size()));
    long differ = 0;
    for (size_t i = 0; i < x.size(); ++i) differ += !same(out[i], pow_pos(x[i], y[i]));
    INFO(to_string(isa));
    CHECK(differ == 0);
  }
}

TEST_CASE("batch: the lanes' atan2 (the attitude error angle) is bitwise the scalar angle_core, on every kernel",
          "[batch]") {
  std::mt19937_64 gen(13);
  std::uniform_real_distribution<double> angle(0, M_PI), radius(0.5, 2.0), expo(-40, 0);
  std::vector<double> s, c;
  for (int i = 0; i < 20003; ++i) {
    const double a = i % 5 == 4 ? std::exp(expo(gen)) : angle(gen), r = radius(gen);
    s.push_back(std::fabs(r * std::sin(a)));
    c.push_back(r * std::cos(a));
  }
  for (auto [a, b] : {std::pair{1.0, 0.0}, {1.0, 1.0}, {1.0, -1.0}, {0x1p-600, -1.0}, {1.0, -0.0}}) s.push_back(a), c.push_back(b);
  for (Isa isa : available_isas()) {
    std::vector<double> out(s.size());
    lane_angle(isa, s.data(), c.data(), out.data(), static_cast<long>(s.size()));
    long differ = 0;
    for (size_t i = 0; i < s.size(); ++i) differ += !same(out[i], powcore::angle_core<double>(s[i], c[i]));
    INFO(to_string(isa));
    CHECK(differ == 0);
  }
}

TEST_CASE("batch: run_problems with each lane's own sensor noise and lag, both schemes, bitwise its scalar rollout",
          "[batch]") {
  Problem base;
  base.scenario.tf = 1.0;
  base.sensor.position = 1e-3;
  base.sensor.seed = 1;
  base.vehicle.actuators.delay_steps = 1;
  test::Rng rng{77};
  std::vector<Problem> pbs;
  for (int i = 0; i < 13; ++i) {
    Problem p = base;
    p.scenario.b0 += rng.vec(0.2);
    p.scenario.R0 = so3_exp(rng.vec(0.4));
    p.sensor.seed = static_cast<std::uint64_t>(100 + i);
    p.sensor.position = i % 3 == 0 ? 0.0 : rng.uniform(5e-4, 3e-3);  // a channel off in some lanes
    p.sensor.velocity = i % 2 ? rng.uniform(5e-4, 2e-3) : 0.0;
    p.sensor.attitude = i % 4 == 1 ? 0.0 : rng.uniform(1e-3, 4e-3);
    p.sensor.angular_velocity = i % 5 == 2 ? rng.uniform(1e-3, 3e-3) : 0.0;
    if (!p.sensor.enabled()) p.sensor.angular_velocity = 1e-3;  // every lane senses (the runner's family)
    p.vehicle.actuators.motor_tau = i % 2 ? 0.0 : rng.uniform(0.01, 0.04);
    p.continuous.kr = rng.uniform(1.0, 2.0);
    pbs.push_back(p);
  }
  for (Scheme scheme : {Scheme::discrete, Scheme::continuous})
    for (const std::string& isa : isas()) {
      BatchOptions opt;
      opt.isa = isa;
      auto runner = make_batch_runner(base, scheme, opt);
      const int W = runner->lanes();
      RolloutWorkspace<double> ws;
      ws.prepare(base);
      std::vector<StepRecord<double>> rows(static_cast<size_t>(base.steps() + 1));
      std::vector<RolloutResult> res(static_cast<size_t>(W));
      long ok = 0;
      for (size_t first = 0; first < pbs.size(); first += static_cast<size_t>(W)) {
        const int count = static_cast<int>(std::min<size_t>(static_cast<size_t>(W), pbs.size() - first));
        std::vector<const Problem*> ptr;
        for (int i = 0; i < count; ++i) ptr.push_back(&pbs[first + static_cast<size_t>(i)]);
        runner->run_problems(ptr.data(), count, res.data());
        for (int i = 0; i < count; ++i) {
          const RolloutResult r = rollout(*ptr[static_cast<size_t>(i)], scheme, ws);
          const RolloutResult& b = res[static_cast<size_t>(i)];
          INFO("isa " << isa << " scheme " << to_string(scheme) << " problem " << first + static_cast<size_t>(i)
                      << ": scalar '" << r.status.message() << "' step " << r.step << ", batch '" << b.status.message()
                      << "' step " << b.step);
          REQUIRE(b.status.code == r.status.code);
          REQUIRE(b.status.message() == r.status.message());
          REQUIRE(b.step == r.step);
          REQUIRE(b.state_rows == r.state_rows);
          runner->copy_rows(i, 0, r.state_rows, rows.data());
          long diff = 0;
          for (long k = 0; k < r.state_rows; ++k)
            diff += compare_rows(rows[static_cast<size_t>(k)], ws.rows[static_cast<size_t>(k)], k >= r.rows);
          CHECK(diff == 0);
          ok += r.ok();
        }
      }
      CHECK(ok >= 10);
    }
}

TEST_CASE("engine: runs of several families, in lanes and alone, on 1 and 2 threads, each bitwise its rollout()",
          "[batch]") {
  Problem base;
  base.scenario.tf = 1.0;
  test::Rng rng{91};
  std::vector<Problem> runs;
  for (int i = 0; i < 9; ++i) {  // family A
    Problem p = base;
    p.scenario.b0 += rng.vec(0.3);
    if (i % 2) p.vehicle.m = base.plant.m * rng.uniform(0.9, 1.1);
    runs.push_back(p);
  }
  for (int i = 0; i < 3; ++i) {  // family B: another grid
    Problem p = base.on_grid({0.02, 1.0});
    p.scenario.R0 = so3_exp(rng.vec(0.5));
    runs.push_back(p);
  }
  Problem alone = base;  // family C, one run: flies scalar
  alone.sensor.velocity = 1e-3;
  runs.push_back(alone);
  std::swap(runs[2], runs[10]);  // the families interleaved
  std::vector<const Problem*> ptr;
  for (const Problem& p : runs) ptr.push_back(&p);
  const int W = lane_width();
  REQUIRE(W >= 2);
  for (bool lanes : {true, false})
    for (int threads : {1, 2}) {
      EngineOptions opt;
      opt.lanes = lanes;
      opt.threads = threads;
      RolloutEngine engine(Scheme::discrete, opt);
      std::vector<RolloutResult> got(runs.size());
      std::vector<std::vector<StepRecord<double>>> rows(runs.size());
      std::vector<int> calls(runs.size(), 0);
      engine.fly(ptr.data(), ptr.size(), [&](std::size_t i, const RolloutResult& r, const RolloutWorkspace<double>& ws) {
        got[i] = r;
        rows[i].assign(ws.rows.begin(), ws.rows.begin() + r.state_rows);
        ++calls[i];  // each index once, from one worker: no race on distinct i
      });
      const RolloutEngine::Plan& plan = engine.last();
      INFO("lanes " << lanes << ", threads " << threads);
      if (lanes) {
        CHECK(plan.lane_groups == (9 + W - 1) / W + (3 + W - 1) / W);
        CHECK(plan.scalar_runs == 1);
      } else {
        CHECK(plan.lane_groups == 0);
        CHECK(plan.scalar_runs == runs.size());
      }
      CHECK(plan.threads == threads);
      std::vector<RolloutResult> only(runs.size());
      engine.fly(ptr.data(), ptr.size(), only.data());
      long diff = 0;
      for (std::size_t i = 0; i < runs.size(); ++i) {
        CHECK(calls[i] == 1);
        RolloutWorkspace<double> ws;
        ws.prepare(runs[i]);
        const RolloutResult r = rollout(runs[i], Scheme::discrete, ws);
        REQUIRE(got[i].status.code == r.status.code);
        REQUIRE(got[i].rows == r.rows);
        REQUIRE(got[i].state_rows == r.state_rows);
        CHECK(only[i].rows == r.rows);
        for (long k = 0; k < r.state_rows; ++k)
          diff += compare_rows(rows[i][static_cast<size_t>(k)], ws.rows[static_cast<size_t>(k)], k >= r.rows);
      }
      CHECK(diff == 0);
    }
  // an exception from the callback reaches the caller
  EngineOptions two;
  two.threads = 2;
  RolloutEngine engine(Scheme::discrete, two);
  CHECK_THROWS_WITH(engine.fly(ptr.data(), ptr.size(),
                               [](std::size_t i, const RolloutResult&, const RolloutWorkspace<double>&) {
                                 if (i == 5) throw std::runtime_error("callback failed");
                               }),
                    Catch::Contains("callback failed"));
  EngineOptions bad;
  bad.batch.isa = "neon";
  CHECK_THROWS_AS(RolloutEngine(Scheme::discrete, bad), UsageError);
  bad.lanes = false;  // no lanes: the kernel is not looked up
  CHECK_NOTHROW(RolloutEngine(Scheme::discrete, bad));
}
