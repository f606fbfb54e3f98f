// The batch rollout (batch/): every lane equals the scalar rollout of the same sample, bit for
// bit (BatchMath::exact), on every kernel this CPU runs, including lanes that fail at different
// steps and for different reasons; what a runner cannot fly is refused.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "batch/batch_rollout.hpp"
#include "batch/engine.hpp"
#include "src/rollout.hpp"
#include "tests/batch_util.hpp"
#include "tests/test_util.hpp"

using namespace ftstune;
using namespace ftstune::batch;
using namespace ftstune::batch_test;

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
    const long ok = check_problems_against_scalar(*runner, pbs, Scheme::discrete, isa);
    const long failed = static_cast<long>(pbs.size()) - ok;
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

