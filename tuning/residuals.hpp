#pragma once
// The tuning problem as nonlinear least squares over the trajectory (Ceres): the residual
// vector of every scenario's rollout, templated on the scalar so that ceres::Jet
// differentiates the whole rollout. Per applied step k (weights w of CostWeights):
//   √(w_pos Δt) b̃_k,  √(w_att Δt) vee(Q_k)  (sin Φ·axis: smooth at Q = I, unlike Φ),
//   √(w_eff Δt) (f_k − mg),  √(w_eff Δt) τ_k,
//   √(w_act Δt) [max(0, f−f_max), max(0, f_min−f), max(0, |τ|−τ_max)]
// and √w_term [b̃_N, vee(Q_N)]; each scenario scaled by 1/√(number of scenarios) (the
// mean). Settling time and Lyapunov terms are not smooth and are left to NLopt. A
// diverged or singular rollout makes the functor return false (Ceres' convention for an
// infeasible point: it shrinks the step), never NaN.

#include <cmath>
#include <vector>

#include "src/rollout.hpp"
#include "tuning/cost.hpp"
#include "tuning/params.hpp"

namespace ftstune {

class TrajectoryResiduals {
 public:
  static constexpr int kPerStep = 13;
  static constexpr int kTerminal = 6;

  TrajectoryResiduals(const Problem& pb, const TuneSpec& spec)
      : pb_(pb), spec_(spec), scenarios_(tuning_scenarios(pb, spec)) {}

  int num_residuals() const {
    int n = 0;
    for (const Problem& s : scenarios_) n += static_cast<int>(s.steps()) * kPerStep + kTerminal;
    return n;
  }
  int num_parameters() const { return static_cast<int>(spec_.parameters.size()); }

  template <class T>
  bool operator()(T const* const* params, T* residuals) const {
    using std::sqrt;
    const CostWeights& w = spec_.weights;
    const double scale = 1.0 / std::sqrt(static_cast<double>(scenarios_.size()));
    int at = 0;
    for (const Problem& s : scenarios_) {
      DiscreteGainsT<T> dg;
      ContinuousGainsT<T> cg;
      apply_parameters<T>(spec_.parameters, params[0], s, dg, cg);
      RolloutWorkspace<T> ws;
      ws.prepare(s);
      ClosedLoopModel<T> model = closed_loop_model<T>(s, spec_.scheme, s.plant.cast<T>(), dg, cg);
      model.record_V_ct = false;  // no residual reads it (a Jet pow per step saved)
      const RolloutResult res = rollout<T>(model, initial_state<T>(s), ws);
      if (!res.ok()) return false;
      const double dt = s.scenario.dt, mg = s.plant.m * s.plant.g;
      const double fmax = w.thrust_max < 0 ? 2 * mg : w.thrust_max;
      const T sp(scale * std::sqrt(w.position * dt)), sa(scale * std::sqrt(w.attitude * dt)),
          se(scale * std::sqrt(w.effort * dt)), sc(scale * std::sqrt(w.actuator * dt)),
          st(scale * std::sqrt(w.terminal));
      const long N = ws.steps;
      for (long k = 0; k < N; ++k) {
        const StepRecord<T>& r = ws.rows[k];
        const Vec3<T> b_err = r.b - r.bd.template cast<T>();
        const Vec3<T> q = vee(r.Rd.transpose() * r.R);
        T* out = residuals + at;
        for (int i = 0; i < 3; ++i) out[i] = sp * b_err(i), out[3 + i] = sa * q(i), out[7 + i] = se * r.tau(i);
        out[6] = se * (r.f - T(mg));
        const T over = r.f > T(fmax) ? T(r.f - T(fmax)) : T(0);
        const T under = r.f < T(w.thrust_min) ? T(T(w.thrust_min) - r.f) : T(0);
        const T tn2 = r.tau.squaredNorm();
        const T tau_over = tn2 > T(w.torque_max * w.torque_max) ? T(sqrt(tn2) - T(w.torque_max)) : T(0);
        out[10] = sc * over, out[11] = sc * under, out[12] = sc * tau_over;
        at += kPerStep;
      }
      const StepRecord<T>& last = ws.rows[N];
      const Vec3<T> b_err = last.b - last.bd.template cast<T>();
      const Vec3<T> q = vee(last.Rd.transpose() * last.R);
      for (int i = 0; i < 3; ++i) residuals[at + i] = st * b_err(i), residuals[at + 3 + i] = st * q(i);
      at += kTerminal;
    }
    return true;
  }

 private:
  Problem pb_;
  TuneSpec spec_;
  std::vector<Problem> scenarios_;
};

}  // namespace ftstune
