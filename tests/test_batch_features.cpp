// Every feature of the scalar rollout in lanes, each lane bitwise its scalar rollout on every
// kernel: sensor noise, actuator saturation, lag and delay, the continuous scheme, each lane's
// own sensors in run_problems; and the rollout engine over several families of runs.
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
      const long ok = check_problems_against_scalar(*runner, pbs, scheme, isa);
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

TEST_CASE("engine: a long series of families restarts its cache and still flies each run as rollout()", "[batch]") {
  Problem base;
  RolloutEngine engine(Scheme::discrete);
  for (int i = 0; i < 40; ++i) {  // 40 families (> the cache's 32), one call each, two runs each (lanes)
    std::vector<Problem> two(2, base.on_grid({0.01, 0.05 + 0.01 * i}));
    two[1].scenario.b0 += Vec3d(0.01, 0, 0);
    const std::vector<const Problem*> ptr{&two[0], &two[1]};
    std::vector<RolloutResult> res(2);
    engine.fly(ptr.data(), 2, res.data());
    RolloutWorkspace<double> ws;
    ws.prepare(two[1]);
    const RolloutResult r = rollout(two[1], Scheme::discrete, ws);
    INFO("family " << i);
    REQUIRE(res[1].rows == r.rows);
    REQUIRE(res[1].status.code == r.status.code);
  }
}

TEST_CASE("families are told apart to the bit: a reference or option differing by the sign of a zero", "[batch]") {
  Problem a, b;
  a.scenario.reference.kind = b.scenario.reference.kind = TrajectoryKind::hover;
  a.scenario.reference.point = Vec3d(0.0, 0, 0);
  b.scenario.reference.point = Vec3d(-0.0, 0, 0);
  CHECK_FALSE(same_lane_family(a, b));
  CHECK(lane_family_mismatch(a, b).find("reference") != std::string::npos);
  RolloutWorkspace<double> ws;
  ws.prepare(a);
  CHECK_FALSE(ws.fits(b));  // its samples' zeros have another sign: prepared again
  Problem c;
  c.options.heading = Vec3d(1, -0.0, 0);
  CHECK_FALSE(same_lane_family(Problem{}, c));
  CHECK(same_lane_family(a, a));
}

TEST_CASE("batch: run_problems with |phi| saturation (fully actuated) and thrust_min in some lanes only", "[batch]") {
  Problem base;
  base.scenario.tf = 1.0;
  base.options.coupling = Coupling::fully_actuated;
  base.options.thrust = ThrustMode::projection;
  test::Rng rng{55};
  std::vector<Problem> pbs;
  for (int i = 0; i < 11; ++i) {
    Problem p = base;
    p.scenario.b0 += rng.vec(0.4);
    p.scenario.v0 = rng.vec(0.5);
    if (i % 3 == 0) p.vehicle.actuators.thrust_max = rng.uniform(8.0, 12.0);  // clips |phi|
    if (i % 3 == 1) p.vehicle.actuators.thrust_min = rng.uniform(6.0, 9.0);   // a floor only
    if (i % 4 == 2) p.vehicle.actuators.motor_tau = 0.03;
    pbs.push_back(p);
  }
  for (const std::string& isa : isas()) {
    BatchOptions opt;
    opt.isa = isa;
    auto runner = make_batch_runner(base, Scheme::discrete, opt);
    CHECK(check_problems_against_scalar(*runner, pbs, Scheme::discrete, isa) >= 8);
  }
  // the limits bite: some rows are clipped
  RolloutWorkspace<double> ws;
  ws.prepare(pbs[0]);
  const RolloutResult r = rollout(pbs[0], Scheme::discrete, ws);
  long clipped = 0;
  for (long k = 0; k < r.rows; ++k) clipped += ws.rows[static_cast<size_t>(k)].clipped;
  CHECK(clipped > 0);
}
