// Noise floors (src/noise_floor.hpp, docs/verification.md), each checked from both sides: sound
// (it covers the rounding measured against long double) and tight (that rounding reaches a
// stated share of it). Along runs: the increments against the long-double one-step map, each
// row's evaluation, each stored state's rounding ρ against the long-double step from the row
// before. Off runs: Q's entry rounding against a long-double product; the ψ and Morse floors
// against that rounding at its worst signs; the V_ct floor against ρ in its worst direction.
// Then: the paper's 64 ε reading against the floors, 𝒱_l's rises in the fully actuated loop,
// the Morse part's accurate form, the tuning cost's count.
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

/// The closed loop in long double with the run's problem, gains and reference samples.
ClosedLoopModel<LD> long_double_model(const Run& r, Scheme scheme) {
  return closed_loop_model<LD>(r.pb, scheme, r.pb.plant.cast<LD>(), r.pb.discrete.cast<LD>(),
                               r.pb.continuous.cast<LD>());
}

/// The law in long double at a stored row's state x_k: that state, the law's record and its command.
struct LongDoubleControl {
  RigidBodyState<LD> x;
  StepRecord<LD> row;
  Vec3<LD> force;
  Mat3<LD> F;
};
LongDoubleControl long_double_control(const ClosedLoop<LD>& loop, long k, const StepRecord<double>& a) {
  LongDoubleControl c{{a.b.cast<LD>(), a.v.cast<LD>(), a.R.cast<LD>(), a.Omega.cast<LD>()}, {}, {}, {}};
  ControllerMemory<LD> mem;
  StepFailure<LD> fail;
  Mat3<LD> R1;
  c.row.v = c.x.v;
  loop.control(k, c.x, mem, c.row, c.force, c.F, R1, fail);
  REQUIRE(fail.status.ok());
  return c;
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

// The rounding a stored state carries (state_rounding: the plant's update and the law's share
// in it) against the long-double one-step map from the previous stored state: the position and
// velocity of row k differ from it by at most ρ_k (sound, every row, row 0 exact) and by a stated
// share of ρ_k somewhere (tight: measured b 0.55-0.88, v 0.068-0.13). (Ω's share of Q's rounding
// is carried by the ψ floor, not by ρ_Ω: it is not compared here.)
TEST_CASE("a stored state's rounding bound against the long-double one-step map, row by row", "[floor]") {
  for (const Problem& pb : {paper(0.01, 5, Coupling::underactuated, 0.5), paper(0.1, 50, Coupling::fully_actuated)}) {
    const Run r = run(pb);
    REQUIRE(r.res.ok());
    const std::vector<StateRounding> rho = state_rounding(closed_loop_model(r.pb, Scheme::discrete), r.ws, r.res.rows, StateSource::lgvi);
    REQUIRE(static_cast<long>(rho.size()) == r.res.rows);
    CHECK(rho[0].b == 0);
    CHECK(rho[0].v == 0);
    CHECK(rho[0].Omega == 0);
    const ClosedLoopModel<LD> m = long_double_model(r, Scheme::discrete);
    const ClosedLoop<LD> loop(m, r.ws.ref);
    double worst_b = 0, worst_v = 0;
    long unsound = 0;
    double row1_error = 0;  // the first update rounds (v_1 = v_0 + Δt g e3 − Δt f/m): ρ_1 must cover it
    for (long k = 1; k < r.res.rows; ++k) {
      const StepRecord<double>& a = r.ws.rows[k - 1];
      const StepRecord<double>& b = r.ws.rows[k];
      const LongDoubleControl c = long_double_control(loop, k - 1, a);
      const Vec3<LD> zero = Vec3<LD>::Zero();
      const RigidBodyState<LD> xn = lgvi_step(m.plant, m.J_inv, m.dt, c.x, c.F, c.force, c.row.tau, zero, zero);
      const double eb = static_cast<double>((b.b.cast<LD>() - xn.b).norm());
      const double ev = static_cast<double>((b.v.cast<LD>() - xn.v).norm());
      unsound += (eb > rho[k].b) + (ev > rho[k].v);
      if (k == 1) row1_error = eb + ev;
      if (rho[k].b > 0) worst_b = std::max(worst_b, eb / rho[k].b);
      if (rho[k].v > 0) worst_v = std::max(worst_v, ev / rho[k].v);
    }
    INFO("dt " << pb.scenario.dt << ", " << to_string(pb.options.coupling) << ": worst error / rho: b " << worst_b
               << ", v " << worst_v);
    CHECK(unsound == 0);
    CHECK(row1_error > 0);
    CHECK(worst_b >= 0.25);
    CHECK(worst_v >= 0.03);
  }
}

// ν_k bounds the rounding of evaluating V at the stored state x_k on its own (docs/verification.md):
// each row's V_pos, 𝒱_l, ½ψᵀJψ and Morse part against the same functions in long double at that
// row's stored state (the position law in long double; ψ and the Morse part from the row's R_d),
// every row, the first and the last included. A soundness check only: past row 0 the floors also
// carry the state's rounding ρ, so it mostly guards row 0 and a row left without a floor (the
// tests above and below measure tightness).
TEST_CASE("every row's floor covers the rounding of evaluating its V there, the last row included", "[floor]") {
  for (const Problem& pb : {paper(0.01, 5, Coupling::underactuated, 0.5), paper(0.1, 50, Coupling::fully_actuated)}) {
    const Run r = run(pb);
    REQUIRE(r.res.ok());
    const ClosedLoopModel<LD> m = long_double_model(r, Scheme::discrete);
    const ClosedLoop<LD> loop(m, r.ws.ref);
    const DiscreteGainsT<LD> g = r.pb.discrete.cast<LD>();
    const Mat3<LD> J = r.pb.plant.J.cast<LD>();
    long unsound = 0, last_nonzero = 0;
    const long last = r.res.rows - 1;
    for (long k = 0; k <= last; ++k) {
      const StepRecord<double>& a = r.ws.rows[k];
      const LongDoubleControl c = long_double_control(loop, k, a);
      const StepRecord<LD>& row = c.row;
      const Mat3<LD> Q = a.Rd.cast<LD>().transpose() * c.x.R;
      const Vec3<LD> psi = c.x.Omega - Q.transpose() * a.Omegad.cast<LD>() + g.kl * z_K(s_K(Q, g.K), g.q());  // (63)
      const double e[4] = {static_cast<double>(std::fabs(LD(a.V_pos) - row.V_pos)),
                           static_cast<double>(std::fabs(LD(a.V_l) - row.V_l)),
                           static_cast<double>(std::fabs(LD(a.V_psi) - psi.dot(J * psi) / 2)),
                           static_cast<double>(std::fabs(LD(a.V_morse) - g.kp * morse(Q, g.K)))};
      const LyapunovFloor& f = r.floors[k];
      const double nu[4] = {f.pos, f.l, f.psi, f.morse};
      for (int c = 0; c < 4; ++c) {
        unsound += e[c] > nu[c];
        if (k == last) last_nonzero += e[c] > 0;
      }
    }
    INFO("dt " << pb.scenario.dt << ", " << to_string(pb.options.coupling));
    CHECK(unsound == 0);
    CHECK(last_nonzero > 0);  // the last row has rounding to cover
  }
}

namespace {

/// max over the 512 sign patterns of E (E_ij = ±e) of |W(Q + E) − W(Q)|, in long double: the
/// worst change of W when each entry of Q carries an error of e (to first order the worst case
/// over |E_ij| ≤ e is at a vertex).
template <class W>
double worst_entry_perturbation(const Mat3d& Q, double e, W value) {
  const Mat3<LD> Ql = Q.cast<LD>();
  const LD base = value(Ql);
  double worst = 0;
  for (int pattern = 0; pattern < 512; ++pattern) {
    Mat3<LD> P = Ql;
    for (int j = 0; j < 9; ++j) P(j) += (pattern >> j & 1) ? LD(e) : LD(-e);
    worst = std::max(worst, static_cast<double>(std::fabs(value(P) - base)));
  }
  return worst;
}

}  // namespace

// The ψ and Morse floors propagate an error of kAttitudeEntryRounding in each entry of Q (the
// rounding-constants test above bounds that error from both sides). Here the test gives Q exactly such an error,
// with the signs that hurt most, and measures the change of ½ψᵀJψ and k_p<I − Q, K> in long
// double: the floor must cover it (sound) and it must reach a stated share of the floor (tight:
// measured 0.33 for ψ, 0.99 for the Morse part's accurate form, 0.78 for its direct form).
TEST_CASE("the psi and Morse floors against Q's entry rounding at its worst signs: sound and tight", "[floor]") {
  const Problem pb;
  const Mat3d J = pb.plant.J;
  const FloorConstants fc = floor_constants(Mat3d::Identity(), J);
  const double eQ = kAttitudeEntryRounding;
  test::Rng rng{11};
  double psi_worst = 0, accurate_worst = 0, direct_worst = 0;
  for (int i = 0; i < 300; ++i) {
    DiscreteGains g = pb.discrete;
    g.kl = i % 3 == 0 ? 0.01 : i % 3 == 1 ? 0.5 : 1.0;
    const double angle = 0.05 + 2.9 * (i % 50) / 50.0;  // c = (tr Q − 1)/2 > 0 below π/2: the accurate form
    const Mat3d Q = so3_exp(Vec3d(angle * rng.vec(1.0).normalized()));
    const Vec3d Omega = rng.vec(2.0), Omegad = rng.vec(2.0);
    // ½ψᵀJψ, ψ = Ω − QᵀΩ_d + k_l z_K(s_K(Q)) (63), with Ω and Ω_d exact (ρ = 0)
    auto V_psi = [&](const Mat3<LD>& P) {
      const Vec3<LD> psi = Omega.cast<LD>() - P.transpose() * Omegad.cast<LD>() +
                           LD(g.kl) * z_K(s_K(P, Vec3<LD>(g.K.cast<LD>())), LD(g.q()));
      return psi.dot(J.cast<LD>() * psi) / 2;
    };
    const Vec3d omega = Omega - Q.transpose() * Omegad, s = s_K(Q, g.K);
    const Vec3d psi = omega + g.kl * z_K(s, g.q());
    const double Vp = psi.dot(J * psi) / 2;
    const double nu_psi = psi_floor(psi, omega, s, g.kl, g.q(), g.K.maxCoeff(), Omegad, Vp, StateRounding{}, fc);
    const double d_psi = worst_entry_perturbation(Q, eQ, V_psi);
    // k_p<I − Q, K> as morse() evaluates it, in both of its forms
    auto V_morse = [&](const Mat3<LD>& P) { return LD(g.kp) * morse(P, Vec3<LD>(g.K.cast<LD>())); };
    const double U = morse(Q, g.K);
    const double nu_morse = morse_floor(Q, g.K, g.kp, U);
    const double d_morse = worst_entry_perturbation(Q, eQ, V_morse);
    INFO("angle " << angle << ", kl " << g.kl << ": psi " << d_psi / nu_psi << ", morse " << d_morse / nu_morse
                  << " of the floor");
    REQUIRE(d_psi <= nu_psi);  // sound
    REQUIRE(d_morse <= nu_morse);
    psi_worst = std::max(psi_worst, d_psi / nu_psi);
    double& morse_worst = Q.trace() > 1 ? accurate_worst : direct_worst;  // c > 0: the accurate form
    morse_worst = std::max(morse_worst, d_morse / nu_morse);
  }
  INFO("worst share of the floor reached: psi " << psi_worst << ", morse accurate " << accurate_worst << ", direct "
                                                << direct_worst);
  CHECK(psi_worst >= 0.2);  // tight
  CHECK(accurate_worst >= 0.5);
  CHECK(direct_worst >= 0.5);
}

// The V_ct floor propagates the rounding ρ a stored state carries (|δb̃| ≤ ρ_b, |δṽ| ≤ ρ_v). The
// largest change of V_ct = ½b̃ᵀb̃ + σᵀσ/(2κ_t), σ = ṽ + κ_t b̃/(b̃ᵀb̃)^q, over those balls is
// |∇_b V| ρ_b + |∇_v V| ρ_v to first order; the gradient by central differences in long double. The
// floor must cover it (sound) and it must reach a stated share of the floor (tight: measured 0.81).
TEST_CASE("the V_ct floor against the state's rounding in its worst direction: sound and tight", "[floor]") {
  const Problem pb;
  const double kt = pb.continuous.kt, q = pb.continuous.q();
  auto V_ct = [&](const Vec3<LD>& b, const Vec3<LD>& v) {
    const LD x = b.squaredNorm();
    const Vec3<LD> sigma = v + LD(kt) * b / std::pow(x, LD(q));
    return b.squaredNorm() / 2 + sigma.squaredNorm() / (2 * LD(kt));
  };
  test::Rng rng{13};
  double worst = 0;
  for (int i = 0; i < 300; ++i) {
    const double scale = std::pow(10.0, -(i % 6));  // |b̃| from ~1 m down to ~1e-5 m
    const Vec3d b = rng.vec(scale), v = rng.vec(scale);
    const Vec3<LD> bl = b.cast<LD>(), vl = v.cast<LD>();
    const LD h = LD(1e-6) * LD(scale);
    Vec3<LD> gb, gv;
    for (int j = 0; j < 3; ++j) {
      const Vec3<LD> e = Vec3<LD>::Unit(j) * h;
      gb(j) = (V_ct(bl + e, vl) - V_ct(bl - e, vl)) / (2 * h);
      gv(j) = (V_ct(bl, vl + e) - V_ct(bl, vl - e)) / (2 * h);
    }
    const StateRounding rho{1e-9 * scale, 1e-9 * scale, 0};  // far above u|b̃|: the propagation dominates
    const double x = b.squaredNorm(), xq = pow_q(x, q);
    const Vec3d sigma = v + kt * b / xq;
    const double V = b.squaredNorm() / 2 + sigma.squaredNorm() / (2 * kt);
    const double nu = continuous_translational_floor(b, v, sigma, xq, q, kt, V, rho);
    const double change = static_cast<double>(gb.norm() * LD(rho.b) + gv.norm() * LD(rho.v));
    INFO("|b| " << b.norm() << ": worst change / floor " << change / nu);
    REQUIRE(change <= nu);  // sound
    worst = std::max(worst, change / nu);
  }
  INFO("worst share of the floor reached " << worst);
  CHECK(worst >= 0.4);  // tight
}

// kRoundingFactor sets the paper's reading "negligible (to machine precision)": ΔV_max within
// 64 ε of the run's largest V. It is a convention, not a bound, but it must be of the size of what
// rounding can produce: the largest threshold ν_k + ν_{k+1} of the (sound, tight) floors over the
// paper's runs, measured 18-91 ε V_max, lies within a factor 8 of it either way. The k_l = 0.5 run's
// rounding-level ΔV_max (README: 2.2e-15; measured 2.2 ε V_max, computed here from the rows) reads
// as rounding, the sampled continuous scheme's rise does not.
TEST_CASE("the paper's 'machine precision' reading (64 eps of the run's largest V) against the floors and the rows",
          "[floor]") {
  double largest_floor = 0, smallest_floor = INFINITY;
  for (const Problem& pb : {paper(0.01, 5, Coupling::underactuated, 0.5), paper(0.01, 5, Coupling::underactuated, 1.0),
                            paper(0.01, 5, Coupling::fully_actuated), paper(0.05, 25, Coupling::fully_actuated),
                            paper(0.1, 50, Coupling::fully_actuated), paper(0.05, 25, Coupling::underactuated, 0.5)}) {
    const Run r = run(pb);
    REQUIRE(r.res.ok());
    const RunSummary s = summarize(r.pb, Scheme::discrete, r.res, r.ws);
    const double floor_share = s.total.noise_floor_max / (kEps * s.total.V_max);
    largest_floor = std::max(largest_floor, floor_share);
    smallest_floor = std::min(smallest_floor, floor_share);
  }
  INFO("largest threshold over a run: " << smallest_floor << " to " << largest_floor << " eps V_max; kRoundingFactor "
                                        << kRoundingFactor);
  CHECK(largest_floor >= kRoundingFactor / 8);
  CHECK(largest_floor <= kRoundingFactor * 8);
  CHECK(smallest_floor >= kRoundingFactor / 8);

  const Problem pb = paper(0.01, 5, Coupling::underactuated, 0.5);
  const Run r = run(pb);
  REQUIRE(r.res.ok());
  double dV = 0, V_max = 0;
  for (long k = 0; k + 1 < r.res.rows; ++k) {
    const double Va = r.ws.rows[k].V(), Vb = r.ws.rows[k + 1].V();  // (97) = (35) + (66)
    dV = std::max(dV, Vb - Va);
    V_max = std::max({V_max, std::fabs(Va), std::fabs(Vb)});
  }
  INFO("dV_max " << dV << ", V_max " << V_max << ": " << dV / (kEps * V_max) << " eps of V_max");
  const RunSummary s = summarize(r.pb, Scheme::discrete, r.res, r.ws);
  CHECK(s.total.dV_max == dV);
  CHECK(s.total.V_max == V_max);
  CHECK(dV > 0);
  CHECK(dV <= kRoundingFactor * kEps * V_max);
  CHECK(s.total.rounding_level_of_run());
  const Run c = run(pb, Scheme::continuous);
  REQUIRE(c.res.ok());
  const RunSummary sc = summarize(c.pb, Scheme::continuous, c.res, c.ws);
  CHECK(sc.total.dV_max > 1e6 * kRoundingFactor * kEps * sc.total.V_max);
  CHECK(!sc.total.rounding_level_of_run());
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
