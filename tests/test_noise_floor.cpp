// Noise floors (src/noise_floor.hpp, docs/verification.md): they bound the difference between a
// rollout's increments and those of the one-step map evaluated in long double from the same
// stored state; 𝒱_l, whose exact identity (52)-(53) makes it fall, has no increment above its
// floor in the run; a planted 1e-9 relative increase is above it; the Morse part is
// accurate near Q = I; the tuning cost counts increments against the floor.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "src/attitude_law.hpp"
#include "src/rollout.hpp"
#include "src/run_summary.hpp"
#include "tests/test_util.hpp"
#include "tuning/cost.hpp"

using namespace ftstune;
using LD = long double;

namespace {

Problem paper(double dt, double tf, Coupling c, double kl = 0.01) {
  Problem pb;  // the defaults are the paper problem's (problems/paper-helix.toml)
  pb.scenario.dt = dt;
  pb.scenario.tf = tf;
  pb.options.coupling = c;
  pb.discrete.kl = kl;
  return pb;
}

struct Run {
  Problem pb;
  RolloutWorkspace<double> ws;
  RolloutResult res;
  std::vector<LyapunovFloor> floors;
};
Run run(const Problem& pb, Scheme scheme = Scheme::discrete) {
  Run r{pb, {}, {}, {}};
  r.ws.prepare(r.pb);
  r.res = rollout(r.pb, scheme, r.ws);
  r.floors = noise_floors(closed_loop_model(r.pb, scheme), r.ws, r.res.rows);
  return r;
}

/// max over k of |ΔV_ct double − ΔV_ct long double| / (ν_k + ν_{k+1}) for the continuous scheme's
/// translational V, the long-double increment from the continuous law and the plant in long
/// double started at the stored double state x_k.
double continuous_error_ratio(const Run& r) {
  ClosedLoopModel<LD> m = closed_loop_model<LD>(r.pb, Scheme::continuous, r.pb.plant.cast<LD>(),
                                                r.pb.discrete.cast<LD>(), r.pb.continuous.cast<LD>());
  const ClosedLoop<LD> loop(m, r.ws.ref);
  double worst = 0;
  for (long k = 0; k + 1 < r.res.rows; ++k) {
    const StepRecord<double>& a = r.ws.rows[k];
    const StepRecord<double>& b = r.ws.rows[k + 1];
    RigidBodyState<LD> x{a.b.cast<LD>(), a.v.cast<LD>(), a.R.cast<LD>(), a.Omega.cast<LD>()};
    StepRecord<LD> row0, row1;
    ControllerMemory<LD> mem0, mem1;
    StepFailure<LD> fail0, fail1;
    Vec3<LD> force;
    Mat3<LD> F, R1;
    loop.control(k, x, mem0, row0, force, F, R1, fail0);
    REQUIRE(fail0.status.ok());
    const Vec3<LD> zero = Vec3<LD>::Zero();
    const RigidBodyState<LD> xn = lgvi_step(m.plant, m.J_inv, m.dt, x, F, force, row0.tau, zero, zero);
    loop.control(k + 1, xn, mem1, row1, force, F, R1, fail1);
    REQUIRE(fail1.status.ok());
    const double e = std::fabs((b.V_ct - a.V_ct) - static_cast<double>(row1.V_ct - row0.V_ct));
    worst = std::max(worst, e / (r.floors[k].ct + r.floors[k + 1].ct));
  }
  return worst;
}

/// max over k of |ΔV_double − ΔV_long double| / (ν_k + ν_{k+1}) for V_pos and 𝒱_l, where the long-double
/// increment is the one-step map (law and plant) in long double from the stored double state x_k.
std::pair<double, double> translational_error_ratio(const Run& r) {
  const ClosedLoopModel<LD> m = closed_loop_model<LD>(r.pb, Scheme::discrete, r.pb.plant.cast<LD>(),
                                                      r.pb.discrete.cast<LD>(), r.pb.continuous.cast<LD>());
  const ClosedLoop<LD> loop(m, r.ws.ref);
  double worst_pos = 0, worst_l = 0;
  for (long k = 0; k + 1 < r.res.rows; ++k) {
    const StepRecord<double>& a = r.ws.rows[k];
    const StepRecord<double>& b = r.ws.rows[k + 1];
    RigidBodyState<LD> x{a.b.cast<LD>(), a.v.cast<LD>(), a.R.cast<LD>(), a.Omega.cast<LD>()};
    StepRecord<LD> row0, row1;
    ControllerMemory<LD> mem0, mem1;
    Vec3<LD> force;
    Mat3<LD> F, R1;
    row0.v = x.v;
    StepFailure<LD> fail0, fail1;
    loop.control(k, x, mem0, row0, force, F, R1, fail0);
    REQUIRE(fail0.status.ok());
    const Vec3<LD> zero = Vec3<LD>::Zero();
    const RigidBodyState<LD> xn = lgvi_step(m.plant, m.J_inv, m.dt, x, F, force, row0.tau, zero, zero);
    row1.v = xn.v;
    loop.control(k + 1, xn, mem1, row1, force, F, R1, fail1);
    REQUIRE(fail1.status.ok());
    const double e_pos = std::fabs((b.V_pos - a.V_pos) - static_cast<double>(row1.V_pos - row0.V_pos));
    const double e_l = std::fabs((b.V_l - a.V_l) - static_cast<double>(row1.V_l - row0.V_l));
    worst_pos = std::max(worst_pos, e_pos / (r.floors[k].pos + r.floors[k + 1].pos));
    worst_l = std::max(worst_l, e_l / (r.floors[k].l + r.floors[k + 1].l));
  }
  return {worst_pos, worst_l};
}

/// The same for ½ψᵀJψ and k_p<I − Q, K> with the desired attitude sequence (R_d, Ω_d) as the rollout's
/// law used it: the attitude law (80) and the update of Ω in long double from the stored state.
std::pair<double, double> attitude_error_ratio(const Run& r) {
  const DiscreteGainsT<LD> g = r.pb.discrete.cast<LD>();
  const Mat3<LD> J = r.pb.plant.J.cast<LD>(), J_inv = J.inverse();
  const LD dt = r.pb.scenario.dt;
  double worst_psi = 0, worst_morse = 0;
  for (long k = 0; k + 1 < r.res.rows; ++k) {
    const StepRecord<double>& a = r.ws.rows[k];
    const StepRecord<double>& b = r.ws.rows[k + 1];
    AttitudeLawInput<LD> in;
    const Mat3<LD> R = a.R.cast<LD>();
    in.Omega = a.Omega.cast<LD>();
    in.Q = a.Rd.cast<LD>().transpose() * R;
    in.F = so3_exp(Vec3<LD>(dt * in.Omega));
    in.Omegad = a.Omegad.cast<LD>();
    in.Omegad_next = b.Omegad.cast<LD>();  // predictive: the law's Ω_d,k+1 is the next row's Ω_d
    in.Q_next = b.Rd.cast<LD>().transpose() * (R * in.F);
    const DiscreteAttitudeOut<LD> att = discrete_attitude_law(g, J, in, dt);
    const Vec3<LD> Omega1 = J_inv * (in.F.transpose() * (J * in.Omega) + dt * att.tau);
    const Vec3<LD> psi1 = Omega1 - in.Q_next.transpose() * in.Omegad_next + g.kl * z_K(s_K(in.Q_next, g.K), g.q());
    const LD dpsi = psi1.dot(J * psi1) / 2 - att.V_psi;
    const LD dmorse = g.kp * (morse(in.Q_next, g.K) - morse(in.Q, g.K));
    worst_psi = std::max(worst_psi, std::fabs((b.V_psi - a.V_psi) - static_cast<double>(dpsi)) /
                                        (r.floors[k].psi + r.floors[k + 1].psi));
    worst_morse = std::max(worst_morse, std::fabs((b.V_morse - a.V_morse) - static_cast<double>(dmorse)) /
                                            (r.floors[k].morse + r.floors[k + 1].morse));
  }
  return {worst_psi, worst_morse};
}

std::vector<double> column(const Run& r, double StepRecord<double>::*field) {
  std::vector<double> v;
  for (long k = 0; k < r.res.rows; ++k) v.push_back(r.ws.rows[k].*field);
  return v;
}

}  // namespace

// Both sides of every floor, on runs whose errors span many orders of magnitude (from ~1 m and
// ~1 rad down to the rounding level): sound, the long-double one-step map's increment is within
// the floor (worst ratio <= 1), and not loose, the worst ratio over a run is above a stated
// share of the floor, measured here (V_pos 0.15-0.31, V_l 0.35, V_psi 0.0046-0.02, V_morse
// 0.039-0.05; V_ct below). The ψ and Morse floors are first-order worst cases of Q's entry
// rounding (kAttitudeEntryRounding), which a run's steps reach only in part: their own test is
// the next one, against the measured rounding of Q itself.
TEST_CASE("noise floors bound the rounding of the increments against a long-double one-step map, tightly",
          "[floor]") {
  static_assert(sizeof(LD) > sizeof(double), "long double must be wider than double for this oracle");
  struct Bounds {
    double pos, l, psi, morse;  // the least worst-ratio each floor must show (its tightness)
  };
  const std::pair<Problem, Bounds> runs[] = {
      {paper(0.1, 50, Coupling::fully_actuated), {0.1, 0.1, 1e-3, 0.01}},
      {paper(0.01, 5, Coupling::underactuated, 1.0), {0.05, 0.1, 1e-3, 0.01}},
      {paper(0.05, 25, Coupling::underactuated, 0.5), {0.05, 0.1, 1e-3, 0.01}}};
  for (const auto& [pb, least] : runs) {
    const Run r = run(pb);
    REQUIRE(r.res.ok());
    const auto [pos, l] = translational_error_ratio(r);
    const auto [psi, mor] = attitude_error_ratio(r);
    INFO("dt " << pb.scenario.dt << ", " << to_string(pb.options.coupling) << ", kl " << pb.discrete.kl
               << ": worst error / threshold: V_pos " << pos << ", V_l " << l << ", V_psi " << psi << ", V_morse "
               << mor);
    CHECK(pos <= 1);  // sound
    CHECK(l <= 1);
    CHECK(psi <= 1);
    CHECK(mor <= 1);
    CHECK(pos >= least.pos);  // tight: the floor is within 1/least of the worst rounding seen
    CHECK(l >= least.l);
    CHECK(psi >= least.psi);
    CHECK(mor >= least.morse);
  }
}

TEST_CASE("the continuous scheme's V_ct floor is sound and tight against a long-double one-step map", "[floor]") {
  for (const Problem& pb : {paper(0.01, 5, Coupling::underactuated), paper(0.05, 10, Coupling::fully_actuated)}) {
    const Run r = run(pb, Scheme::continuous);
    REQUIRE(r.res.ok());
    const double ct = continuous_error_ratio(r);
    INFO("dt " << pb.scenario.dt << ", " << to_string(pb.options.coupling) << ": worst V_ct error / threshold " << ct);
    CHECK(ct <= 1);
    CHECK(ct >= 0.01);
  }
}

TEST_CASE("the rounding constants of the floors: u is double's unit roundoff, Q's entry bound is sound and tight",
          "[floor]") {
  CHECK(kUnitRoundoff == std::numeric_limits<double>::epsilon() / 2);
  // Q = R_dᵀ (R_k F_k), F_k = exp(Δt Ω_k^), formed in double from double R_d, R_k, Ω_k, against
  // the same product in long double: the worst entry error over many random rotations and rates
  // (measured 3.05 u) must be within kAttitudeEntryRounding (10 u) and above a fifth of it
  test::Rng rng{5};
  double worst = 0;
  for (int i = 0; i < 100000; ++i) {
    const Mat3d R = so3_exp(Vec3d(rng.vec(3.0)));
    const Mat3d Rd = so3_exp(Vec3d(rng.vec(3.0)));
    const double dt = i % 3 == 0 ? 0.1 : i % 3 == 1 ? 0.01 : 0.05;
    const Vec3d Omega = rng.vec(i % 2 ? 5.0 : 0.5);
    const Mat3d F = so3_exp(Vec3d(dt * Omega));
    const Mat3d Q = Rd.transpose() * Mat3d(R * F);
    const Mat3<LD> Fl = so3_exp(Vec3<LD>(static_cast<LD>(dt) * Omega.cast<LD>()));
    const Mat3<LD> Ql = Rd.cast<LD>().transpose() * (R.cast<LD>() * Fl);
    for (int j = 0; j < 9; ++j) worst = std::max(worst, static_cast<double>(std::fabs(static_cast<LD>(Q(j)) - Ql(j))));
  }
  INFO("worst entry error of Q " << worst / kUnitRoundoff << " u; bound " << kAttitudeEntryRounding / kUnitRoundoff << " u");
  CHECK(worst <= kAttitudeEntryRounding);
  CHECK(worst >= kAttitudeEntryRounding / 5);
}

TEST_CASE("fully actuated, dt = 0.1, T = 50: V_l has no significant positive increment, a planted 1e-9 is",
          "[floor]") {
  const Run r = run(paper(0.1, 50, Coupling::fully_actuated));
  REQUIRE(r.res.ok());
  const std::vector<double> V = column(r, &StepRecord<double>::V_l);
  std::vector<double> nu;
  for (const LyapunovFloor& f : r.floors) nu.push_back(f.l);
  const IncrementStats s = increments_of(V, nu);
  CHECK(s.positive > 50);  // rounding makes V_l rise where |b_err| < 1e-10 m while |b| = 15 m ...
  CHECK(s.significant == 0);  // ... never above the precision V_l can be computed to
  long relative_count = 0;   // the former threshold, 64 eps max(|V_k|, |V_k+1|), counted them
  for (size_t k = 0; k + 1 < V.size(); ++k)
    relative_count += V[k + 1] - V[k] > 64 * kEps * std::max(std::fabs(V[k]), std::fabs(V[k + 1]));
  CHECK(relative_count > 50);
  // a planted increase of 1e-9 relative at one step of the transient, where the floor is far below
  size_t j = 0;
  while (j + 1 < V.size() && !(V[j] > 0 && nu[j] + nu[j + 1] < 1e-12 * V[j] && V[j + 1] < V[j])) ++j;
  REQUIRE(j + 1 < V.size());
  std::vector<double> planted = V;
  planted[j + 1] = V[j] * (1 + 1e-9);
  const IncrementStats p = increments_of(planted, nu);
  CHECK(p.significant == 1);
  CHECK(p.argmax_significant_step == static_cast<long>(j));
  // while |b_err| > 1 mm and V_l > 1e-6 the floor is far below 1e-9 V_l: a planted 1e-9 is seen on every such step
  double worst = 0;
  for (long k = 0; k < r.res.rows; ++k)
    if ((r.ws.rows[k].b - r.ws.rows[k].bd).norm() > 1e-3 && V[k] > 1e-6) worst = std::max(worst, nu[k] / V[k]);
  INFO("largest floor / V_l there: " << worst);
  CHECK(worst < 1e-10);
  CHECK(worst > 0);
}

TEST_CASE("the Morse part <I - Q, K> is accurate near Q = I (against long double), where 1 - Q_ii is not", "[floor]") {
  const Vec3d K(1.5, 1.25, 1.0);
  test::Rng rng{11};
  double worst = 0, worst_direct_at_1e6 = 0;
  for (double log_theta = -12; log_theta <= std::log10(3.1); log_theta += 0.25) {
    for (int trial = 0; trial < 8; ++trial) {
      const Vec3d n = rng.vec(1.0).normalized();
      const LD theta = std::pow(10.0L, static_cast<LD>(log_theta));
      const Mat3<LD> Q_ld = so3_exp(Vec3<LD>(theta * n.cast<LD>()));
      const Mat3d Q = Q_ld.cast<double>();
      // the exact value at the exact rotation: 2 sin²(θ/2) nᵀ(tr K·I − K)n; Q's rounding to double moves it
      // by a few u relative (its skew part keeps its relative precision)
      const Vec3<LD> nl = n.cast<LD>();
      const LD w = (K.sum() - K(0)) * nl(0) * nl(0) + (K.sum() - K(1)) * nl(1) * nl(1) + (K.sum() - K(2)) * nl(2) * nl(2);
      const LD exact = 2 * std::sin(theta / 2) * std::sin(theta / 2) * w;
      const double rel = static_cast<double>(std::fabs(static_cast<LD>(morse(Q, K)) - exact) / exact);
      worst = std::max(worst, rel);
      if (std::fabs(log_theta + 6) < 1e-9)
        worst_direct_at_1e6 = std::max(worst_direct_at_1e6, static_cast<double>(
                                                                std::fabs(static_cast<LD>(morse_direct(Q, K)) - exact) / exact));
    }
  }
  INFO("worst relative error " << worst << " (" << worst / kEps << " eps); the direct form at theta = 1e-6: "
                               << worst_direct_at_1e6);
  CHECK(worst < 16 * kEps);
  CHECK(worst_direct_at_1e6 > 1e-6);  // the form printed in (66) loses ~10 digits there
  // both forms agree on SO(3) away from I (the branch at cos θ = 0 is continuous)
  for (double theta : {1.5, 1.5707963, 1.5707964, 1.6, 2.5, 3.14}) {
    const Mat3d Q = so3_exp(Vec3d(theta * Vec3d(0.3, -0.5, 0.8).normalized()));
    CHECK(morse(Q, K) == Approx(morse_direct(Q, K)).epsilon(1e-14));
  }
}

TEST_CASE("robust-tuned gains, dt = 0.01: the Morse part's rounding is gone from V, its genuine rises stay significant",
          "[floor]") {
  // the robust tuning of the README (k_l = 1, Gamma = 0.133, beta = 0.0795, kappa = 0.00236): with the
  // direct 1 - Q_ii form, dV_max was 1.58e-15 (rounding of the Morse part near Q = I); the rises left are
  // the Morse part's own (the cross term of (74)), of relative size ~1e-4, far above the floor
  Problem pb = paper(0.01, 5, Coupling::underactuated, 1.0);
  pb.discrete.Gamma = 0.133;
  pb.discrete.beta = 0.0795;
  pb.discrete.kappa = 0.00236;
  const Run r = run(pb);
  REQUIRE(r.res.ok());
  std::vector<double> V, nu, direct;
  for (long k = 0; k < r.res.rows; ++k) {
    const StepRecord<double>& row = r.ws.rows[k];
    V.push_back(row.V());
    nu.push_back(floor_V(row, r.floors[k]));
    const Mat3d Q = row.Rd.transpose() * row.R;
    direct.push_back(row.V_pos + row.V_psi + pb.discrete.kp * morse_direct(Q, pb.discrete.K));
  }
  const IncrementStats s = increments_of(V, nu);
  INFO("significant " << s.significant << " of " << s.positive << ", largest " << s.dV_max_significant);
  CHECK(s.significant == s.positive);  // every rise is above the floor ...
  CHECK(s.significant > 50);
  CHECK(s.dV_max < 5e-16);  // ... and the largest is the genuine 2.0e-16, not the direct form's 1.6e-15
  double worst_relative = 0, direct_max = 0;
  for (size_t k = 0; k + 1 < V.size(); ++k) {
    if (V[k + 1] > V[k] + nu[k] + nu[k + 1]) worst_relative = std::max(worst_relative, (V[k + 1] - V[k]) / V[k]);
    direct_max = std::max(direct_max, direct[k + 1] - direct[k]);
  }
  CHECK(worst_relative > 1e-5);   // relative ~1e-4: a real rise, not rounding
  CHECK(direct_max > 1e-15);      // the direct form's cancellation, as the issue measured it
}

TEST_CASE("the tuning cost's Lyapunov term counts the increments above the noise floor", "[floor][tuning]") {
  Problem pb = paper(0.05, 25, Coupling::fully_actuated);
  const ClosedLoopModel<double> model = closed_loop_model(pb, Scheme::discrete);
  RolloutWorkspace<double> ws;
  ws.prepare(pb);
  const RolloutResult res = rollout(model, initial_state<double>(pb), ws);
  REQUIRE(res.ok());
  CostWeights w;
  w.position = w.attitude = 0;
  w.lyapunov = 1;
  REQUIRE(rollout_cost(model, w, res, ws).terms[kLyapunov] == 0);  // V falls on every step of this run
  const std::vector<LyapunovFloor> fl = noise_floors(model, ws, res.rows);
  // the step where the floor of V is smallest against V: plant rises of half and twice the threshold
  long j = 1;
  double best = HUGE_VAL;
  for (long k = 1; k + 2 < res.rows; ++k) {
    const double thr = floor_V(ws.rows[k], fl[k]) + floor_V(ws.rows[k + 1], fl[k + 1]);
    if (thr / ws.rows[k].V() < best) best = thr / ws.rows[k].V(), j = k;
  }
  const double thr = floor_V(ws.rows[j], fl[j]) + floor_V(ws.rows[j + 1], fl[j + 1]);
  INFO("step " << j << ": threshold " << thr << " = " << thr / (kEps * ws.rows[j].V()) << " eps V");
  REQUIRE(thr < 32 * kEps * ws.rows[j].V());  // so the former 64 eps |V| would not count the planted 2x
  for (double factor : {0.5, 2.0}) {
    RolloutWorkspace<double> planted = ws;
    const double V0 = ws.rows[j].V();
    planted.rows[j + 1].V_psi += (V0 + factor * thr) - ws.rows[j + 1].V();  // V_{j+1} = V_j + factor·threshold
    const double dV = planted.rows[j + 1].V() - planted.rows[j].V();
    const double lyap = rollout_cost(model, w, res, planted).terms[kLyapunov];
    if (factor < 1) CHECK(lyap == 0);
    else CHECK(lyap == Approx(dV).epsilon(1e-6));
  }
}
