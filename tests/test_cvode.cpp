// The CVODE plant: conservation laws of the torque-free body, analytic free fall and
// hover, the LGVI model's convergence order against CVODE, the continuous closed loop's
// Lyapunov decrease and analytic V̇, and failures reported as a status.
#include <catch2/catch.hpp>
#include <cmath>

#include "src/cvode_plant.hpp"
#include "src/disturbance.hpp"
#include "tests/test_util.hpp"

using namespace ftstune;

namespace {
void no_input(double, const RigidBodyState<double>&, const void*, Vec3d& f, Vec3d& tau) {
  f.setZero();
  tau.setZero();
}
void hover_input(double, const RigidBodyState<double>&, const void* ctx, Vec3d& f, Vec3d& tau) {
  const Plant* p = static_cast<const Plant*>(ctx);
  f = p->m * p->g * Vec3d::UnitZ();
  tau.setZero();
}
// smooth open-loop inputs for the convergence-order test
Vec3d smooth_force(double t) { return Vec3d(3 * std::sin(2 * t), -2 * std::cos(1.5 * t), 38 + 4 * std::sin(t)); }
Vec3d smooth_torque(double t) { return Vec3d(0.02 * std::cos(3 * t), 0.015 * std::sin(2 * t), -0.01 * std::cos(t)); }
void smooth_input(double t, const RigidBodyState<double>&, const void*, Vec3d& f, Vec3d& tau) {
  f = smooth_force(t);
  tau = smooth_torque(t);
}
std::vector<double> grid(double T, int n) {
  std::vector<double> t;
  for (int i = 1; i <= n; ++i) t.push_back(T * i / n);
  return t;
}
}  // namespace

// The conservation error grows with rtol and time (momentum RJΩ accumulates the phase error
// of R): at the default rtol = 1e-10 it is ~1e-8 over 10 s; at rtol = 1e-12 below 1e-9.
TEST_CASE("torque-free body (non-symmetric J): energy and inertial angular momentum conserved, R orthogonal", "[cvode]") {
  Plant plant;
  plant.J << 0.0820, 0.0031, -0.0012, 0.0031, 0.0845, 0.0020, -0.0012, 0.0020, 0.1377;
  test::Rng rng{31};
  auto uni = [&]() { return rng.uniform(-1, 1); };
  for (int trial = 0; trial < 4; ++trial) {
    RigidBodyState<double> x0{Vec3d::Zero(), Vec3d::Zero(), so3_exp(Vec3d(uni(), uni(), uni())),
                              Vec3d(3 * uni(), 3 * uni(), 3 * uni())};
    Plant free = plant;
    free.g = 0;
    CvodeSettings cv;
    cv.rtol = cv.atol = 1e-12;
    cv.method = trial % 2 ? CvodeMethod::adams : CvodeMethod::bdf;
    std::vector<RigidBodyState<double>> out;
    CvodeStats st;
    REQUIRE(integrate_open_loop(free, cv, x0, grid(10.0, 100), &no_input, nullptr, out, st).ok());
    const double E0 = 0.5 * x0.Omega.dot(plant.J * x0.Omega);
    const Vec3d H0 = x0.R * plant.J * x0.Omega;
    double worst_E = 0, worst_H = 0, worst_R = 0;
    for (const auto& x : out) {
      worst_E = std::max(worst_E, std::fabs(0.5 * x.Omega.dot(plant.J * x.Omega) - E0) / E0);
      worst_H = std::max(worst_H, (x.R * plant.J * x.Omega - H0).norm() / H0.norm());
      worst_R = std::max(worst_R, orthogonality_error(x.R));
    }
    INFO("energy " << worst_E << ", momentum " << worst_H << ", orthogonality " << worst_R << ", steps " << st.steps);
    CHECK(worst_E <= 1e-9);
    CHECK(worst_H <= 1e-9);
    CHECK(worst_R <= 1e-10);
  }
}

TEST_CASE("free fall and hover match their analytic solutions", "[cvode]") {
  const Plant plant;
  const CvodeSettings cv;
  const RigidBodyState<double> x0{Vec3d(1, -2, 0.5), Vec3d(0.3, 0.1, -2.0), so3_exp(Vec3d(0.2, -0.1, 0.4)),
                                  Vec3d::Zero()};
  std::vector<RigidBodyState<double>> out;
  CvodeStats st;
  const std::vector<double> t = grid(3.0, 30);
  REQUIRE(integrate_open_loop(plant, cv, x0, t, &no_input, nullptr, out, st).ok());
  double worst = 0;
  for (size_t i = 0; i < t.size(); ++i) {
    const Vec3d b = x0.b + x0.v * t[i] + 0.5 * plant.g * t[i] * t[i] * Vec3d::UnitZ();
    const Vec3d v = x0.v + plant.g * t[i] * Vec3d::UnitZ();
    worst = std::max(worst, (out[i].b - b).norm() / std::max(1.0, b.norm()) +
                                (out[i].v - v).norm() / std::max(1.0, v.norm()) + (out[i].R - x0.R).norm());
  }
  INFO("worst relative error " << worst);
  CHECK(worst <= 1e-9);
  RigidBodyState<double> h0{Vec3d(0, 0, -1), Vec3d::Zero(), Mat3d::Identity(), Vec3d::Zero()};
  REQUIRE(integrate_open_loop(plant, cv, h0, t, &hover_input, &plant, out, st).ok());
  for (const auto& x : out) CHECK((x.b - h0.b).norm() + x.v.norm() + (x.R - h0.R).norm() <= 1e-9);
}

TEST_CASE("the LGVI model converges to CVODE at first order in dt (open loop, smooth inputs)", "[cvode]") {
  const Plant plant;
  const double T = 2.0;
  const RigidBodyState<double> x0{Vec3d::Zero(), Vec3d(0.5, 0, 0), Mat3d::Identity(), Vec3d(0.4, -0.3, 0.6)};
  std::vector<RigidBodyState<double>> ref;
  CvodeStats st;
  CvodeSettings cv;
  cv.rtol = cv.atol = 1e-12;
  REQUIRE(integrate_open_loop(plant, cv, x0, {T}, &smooth_input, nullptr, ref, st).ok());
  std::vector<double> dts, errs;
  const Mat3d J_inv = plant.J.inverse();
  for (double dt = 0.02; dt >= 0.02 / 16 - 1e-15; dt /= 2) {
    RigidBodyState<double> x = x0;
    const long n = std::lround(T / dt);
    for (long k = 0; k < n; ++k) {
      // inputs sampled at the midpoint of each step: the first-order error is then the scheme's own
      const double tm = (k + 0.5) * dt;
      x = lgvi_step(plant, J_inv, dt, x, so3_exp(Vec3d(dt * x.Omega)), smooth_force(tm), smooth_torque(tm),
                    Vec3d::Zero().eval(), Vec3d::Zero().eval());
    }
    const double err = (x.b - ref[0].b).norm() + (x.v - ref[0].v).norm() +
                       so3_log(x.R.transpose() * ref[0].R).norm() + (x.Omega - ref[0].Omega).norm();
    dts.push_back(dt);
    errs.push_back(err);
  }
  // least-squares slope of log(err) against log(dt)
  double mx = 0, my = 0;
  for (size_t i = 0; i < dts.size(); ++i) mx += std::log(dts[i]), my += std::log(errs[i]);
  mx /= dts.size();
  my /= dts.size();
  double sxy = 0, sxx = 0;
  for (size_t i = 0; i < dts.size(); ++i) {
    sxy += (std::log(dts[i]) - mx) * (std::log(errs[i]) - my);
    sxx += (std::log(dts[i]) - mx) * (std::log(dts[i]) - mx);
  }
  const double order = sxy / sxx;
  INFO("errors " << errs[0] << " ... " << errs.back() << ", fitted order " << order);
  CHECK(order > 0.9);
  CHECK(order < 1.1);
}

TEST_CASE("continuous closed loop (derived torque): V non-increasing along CVODE, V̇ = the analytic rate", "[cvode]") {
  Problem pb;
  pb.options.coupling = Coupling::fully_actuated;  // the translational V̇ needs φ_c applied
  pb.scenario.dt = 0.001;
  pb.scenario.tf = 1.0;
  pb.cvode.mode = CvodeMode::continuous;
  RolloutWorkspace<double> ws;
  ws.prepare(pb);
  CvodeStats st;
  const RolloutResult res = rollout_cvode(pb, Scheme::continuous, CvodeMode::continuous, ws, st);
  INFO(res.status.message() << " " << st.message);
  REQUIRE(res.status == StatusCode::ok);
  REQUIRE(res.rows > 900);
  std::vector<double> V(res.rows), Vdot(res.rows);
  for (long k = 0; k < res.rows; ++k) {
    const auto& r = ws.rows[k];
    const ContinuousLyapunov l = continuous_lyapunov(pb, r.t, {r.b, r.v, r.R, r.Omega});
    REQUIRE(l.status.ok());
    V[k] = l.V;
    Vdot[k] = l.Vdot;
  }
  // V from the solution is accurate to ~rtol·|x|·|∇V|; allow 100·rtol·V_0 per step
  const double tol = 100 * pb.cvode.rtol * V[0];
  double worst_rise = 0, worst_rate = 0;
  for (long k = 0; k + 1 < res.rows; ++k) worst_rise = std::max(worst_rise, V[k + 1] - V[k]);
  for (long k = 1; k + 1 < res.rows; k += 10) {
    const double fd = (V[k + 1] - V[k - 1]) / (2 * pb.scenario.dt);
    worst_rate = std::max(worst_rate, std::fabs(fd - Vdot[k]) / std::fabs(Vdot[k]));
  }
  INFO("V0 = " << V[0] << ", largest rise " << worst_rise << " (tol " << tol << "), worst relative V̇ error " << worst_rate);
  CHECK(worst_rise <= tol);
  CHECK(worst_rate <= 1e-3);  // central difference error O(h² V⃛) with h = 1e-3
}

// (the continuous scheme: its gains are in continuous time; the discrete law's act per step,
// so at dt = 0.001 it commands ~1/dt² forces the underactuated vehicle cannot follow)
TEST_CASE("the sampled-data loop on CVODE at small dt approaches the LGVI rollout", "[cvode]") {
  // |b_lgvi − b_cvode| at T for a step dt and the hold of the CVODE plant
  auto gap = [](double dt, CvodeHold hold) {
    Problem pb;
    pb.scenario.dt = dt;
    pb.scenario.tf = 0.5;
    pb.cvode.hold = hold;
    RolloutWorkspace<double> wl, wc;
    wl.prepare(pb);
    wc.prepare(pb);
    REQUIRE(rollout(pb, Scheme::continuous, wl).status == StatusCode::ok);
    CvodeStats st;
    REQUIRE(rollout_cvode(pb, Scheme::continuous, CvodeMode::sampled, wc, st).status == StatusCode::ok);
    CHECK(st.restarts == wc.steps);
    return (wl.rows.back().b - wc.rows.back().b).norm();
  };
  // holding the inertial force f_k R_k e3 (the LGVI model's own assumption)
  const double db = gap(0.001, CvodeHold::force);
  INFO("|b_lgvi - b_cvode| at T = " << db);
  CHECK(db < 1e-3);
  CHECK(db > 0);
  // holding the thrust magnitude (the force turns with the body): a larger gap, shrinking at first order
  const double g2 = gap(0.002, CvodeHold::thrust), g1 = gap(0.001, CvodeHold::thrust);
  INFO("thrust hold: gap " << g2 << " at dt = 0.002, " << g1 << " at dt = 0.001");
  CHECK(g1 > db);
  CHECK(g2 / g1 > 1.6);
  CHECK(g2 / g1 < 2.5);
}

TEST_CASE("a CVODE failure comes back as a status with CVODE's message", "[cvode]") {
  Problem pb;
  pb.scenario.tf = 0.5;
  pb.cvode.max_steps = 2;  // far too few steps per sample
  RolloutWorkspace<double> ws;
  ws.prepare(pb);
  CvodeStats st;
  const RolloutResult res = rollout_cvode(pb, Scheme::discrete, CvodeMode::sampled, ws, st);
  CHECK(res.status == StatusCode::solver_failed);  // a solver failure is not a divergence
  CHECK(st.message.find("CV_TOO_MUCH_WORK") != std::string::npos);
  CHECK(res.status.message().find("CV_TOO_MUCH_WORK") != std::string::npos);
  CHECK(res.step == 1);  // it failed integrating the first sample interval, [t_0, t_1)
  pb.cvode.max_steps = 100000;
  pb.cvode.rtol = pb.cvode.atol = 1e-300;  // impossible accuracy
  const RolloutResult r2 = rollout_cvode(pb, Scheme::discrete, CvodeMode::sampled, ws, st);
  CHECK(r2.status == StatusCode::solver_failed);
  CHECK_FALSE(st.message.empty());
}

TEST_CASE("the sampled CVODE loop runs the rollout's own step: its failures, first row and actuators are the LGVI rollout's",
          "[cvode]") {
  // the same failure, step, rows and message from both plants (the step kernel is one)
  auto both = [](const Problem& pb, Scheme scheme) {
    RolloutWorkspace<double> wl, wc;
    wl.prepare(pb);
    wc.prepare(pb);
    CvodeStats st;
    const RolloutResult l = rollout(pb, scheme, wl);
    const RolloutResult c = rollout_cvode(pb, scheme, CvodeMode::sampled, wc, st);
    INFO("LGVI '" << l.status.message() << "' at " << l.step << ", CVODE '" << c.status.message() << "' at " << c.step);
    CHECK(c.status.code == l.status.code);
    CHECK(c.status.message() == l.status.message());
    CHECK(c.step == l.step);
    CHECK(c.rows == l.rows);
    CHECK(c.state_rows == l.state_rows);
    return l;
  };
  Problem overflow;
  overflow.scenario.reference.omega = 1e160;  // the reference overflows: named with its step
  const RolloutResult r = both(overflow, Scheme::discrete);
  CHECK(r.status.message().find("overflow at step 0") != std::string::npos);
  Problem vct;
  vct.continuous.kt = 5e-324;  // V_ct overflows at step 0
  CHECK(both(vct, Scheme::continuous).status == StatusCode::non_finite);
  Problem singular;  // b̃_0 = 0 with ṽ_0 ≠ 0: the position law (37) is singular at step 0
  singular.scenario.b0 = singular.scenario.reference.at(0).b;
  singular.scenario.v0 = Vec3d(0.3, 0, 0);
  CHECK(both(singular, Scheme::discrete).status == StatusCode::singular);
  Problem outside;
  outside.scenario.b0 += Vec3d(2 * outside.options.max_position_error, 0, 0);
  CHECK(both(outside, Scheme::discrete).status.message().find("initial state") != std::string::npos);

  // with sensors and actuators: row 0 (the same state, law, sensors and actuators) is the same
  // in every column, and rows 1.. apply the delayed, clipped, lagged command on both plants
  Problem pb;
  pb.scenario.tf = 0.3;
  pb.sensor.position = 1e-3;
  pb.sensor.angular_velocity = 2e-3;
  pb.sensor.seed = 5;
  pb.vehicle.actuators.delay_steps = 2;
  pb.vehicle.actuators.motor_tau = 0.02;
  pb.vehicle.actuators.torque_max = Vec3d(0.3, 0.3, 0.3);
  RolloutWorkspace<double> wl, wc;
  wl.prepare(pb);
  wc.prepare(pb);
  CvodeStats st;
  REQUIRE(rollout(pb, Scheme::discrete, wl).ok());
  REQUIRE(rollout_cvode(pb, Scheme::discrete, CvodeMode::sampled, wc, st).ok());
  const StepRecord<double>& a = wl.rows[0];
  const StepRecord<double>& b = wc.rows[0];
  CHECK(a.f == b.f);
  CHECK(a.tau == b.tau);
  CHECK(a.f_applied == b.f_applied);
  CHECK(a.tau_applied == b.tau_applied);
  CHECK(a.V_pos == b.V_pos);
  CHECK(a.V_psi == b.V_psi);
  // the delay: rows 0 and 1 apply the trim (m g, no torque), on both plants
  for (const RolloutWorkspace<double>* w : {&wl, &wc})
    for (long k = 0; k < 2; ++k) {
      CHECK(w->rows[static_cast<size_t>(k)].tau_applied.norm() < 1e-12);  // the lag from zero towards zero
      CHECK(w->rows[static_cast<size_t>(k)].f_applied == Approx(pb.plant.m * pb.plant.g));
    }
  // the last row applies nothing (no interval follows it): the command, on both plants
  CHECK(wc.rows.back().f_applied == wc.rows.back().f);
  CHECK(wl.rows.back().f_applied == wl.rows.back().f);
}
