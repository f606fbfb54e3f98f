#pragma once
// The closed loop's step, written once for every driver and every scalar type: the LGVI
// rollout (src/rollout.hpp) in double, in ceres::Jet and in W SIMD lanes (batch/), and the
// sampled loop on the CVODE plant (src/cvode_plant.cpp). Per step k:
//
//   row k      ← the state x_k and the reference at t_k
//   x̂_k        = x_k, or the sensors' measurement of it ([sensor])
//   law        ← the controller at (k, x̂_k) (src/closed_loop.hpp): row k's law columns, the
//                force it believes the plant receives, F_k = exp(Δt Ω̂_k^)
//   rescore    ← the Lyapunov values on the true state (with sensor noise)
//   checks     ← the law defined, the control input and every Lyapunov value finite
//   actuate    ← the command through the delay line, saturation and lag ([vehicle]): what
//                the plant receives over [t_k, t_k+1)
//   plant      ← the driver's: the LGVI step (15) with the disturbances, or CVODE with the
//                held input
//   accept     ← x_{k+1} within the bounds
//
// A lane that fails stops with the status, step and rows the double rollout reports for it;
// its state is frozen and the other lanes go on (a plain scalar: the rollout ends). Allocates
// nothing per step.

#include <cmath>
#include <vector>

#include "src/closed_loop.hpp"
#include "src/numeric.hpp"
#include "src/plant.hpp"
#include "src/problem.hpp"
#include "src/rollout_end.hpp"
#include "src/step_record.hpp"

namespace ftstune {

/// Initial state from the problem's scenario, cast to T.
template <class T>
RigidBodyState<T> initial_state(const Problem& pb) {
  return {pb.scenario.b0.cast<T>(), pb.scenario.v0.cast<T>(), pb.scenario.R0.cast<T>(),
          pb.scenario.Omega0.cast<T>()};
}

/// The lanes whose state is finite and within the problem's bounds
/// (options.max_position_error from the reference bd, options.max_angular_velocity).
template <class T>
mask_t<T> within_bounds(const Problem& pb, const RigidBodyState<T>& x, const Vec3d& bd) {
  const Vec3<T> b_err = x.b - bd.template cast<T>();
  const double pmax = pb.options.max_position_error, wmax = pb.options.max_angular_velocity;
  return finite_mask(x.b) && finite_mask(x.v) && finite_mask(x.R) && finite_mask(x.Omega) &&
         !(b_err.squaredNorm() > T(pmax * pmax)) && !(x.Omega.squaredNorm() > T(wmax * wmax));
}

/// Writes the state at step k and its reference into a row (the rest is the law's).
template <class T>
void begin_row(StepRecord<T>& row, long k, double t, const RigidBodyState<T>& x, const ReferenceSample& ref) {
  row.k = k;
  row.t = t;
  row.b = x.b;
  row.v = x.v;
  row.R = x.R;
  row.Omega = x.Omega;
  row.bd = ref.b;
  row.vd = ref.v;
}

/// Lane-wise choice of a state (a plain scalar: m ? a : b).
template <class T>
RigidBodyState<T> where_state(const mask_t<T>& m, const RigidBodyState<T>& a, const RigidBodyState<T>& b) {
  if (all(m)) return a;
  return {where(m, a.b, b.b), where(m, a.v, b.v), where(m, a.R, b.R), where(m, a.Omega, b.Omega)};
}

/// The force (`force`) or torque disturbance at (t, k) of each lane's problem.
template <class T>
Vec3<T> disturbance_at(const ClosedLoopModel<T>& m, bool force, double t, long k) {
  const auto channel = [force](const Problem& p) -> const Disturbance& {
    return force ? p.disturbance.force : p.disturbance.torque;
  };
  if constexpr (is_lane_type_v<T>) {
    if (m.lanes_differ) {
      bool any_lane = false;
      for (int l = 0; l < lane_traits<T>::lanes; ++l) any_lane = any_lane || channel(m.lane_pb(l)).kind != DisturbanceKind::none;
      if (!any_lane) return Vec3<T>::Zero();
      return matrix_from_lanes<T, 3, 1>([&](int l) { return channel(m.lane_pb(l)).at(t, k); });
    }
  }
  return channel(m.pb()).at(t, k).template cast<T>();
}

/// What the laws read at step k: the true state x, or each lane's sensors' measurement of it.
template <class T>
RigidBodyState<T> measured_state(const ClosedLoopModel<T>& m, const RigidBodyState<T>& x, long k) {
  if constexpr (is_lane_type_v<T>) {
    if (m.lanes_differ) {
      // SensorNoise::measure per lane: a channel a lane does not have leaves its bits alone
      RigidBodyState<T> out = x;
      const auto sensor = [&](int l) -> const SensorNoise& { return m.lane_pb(l).sensor; };
      const auto add = [&](Vec3<T>& to, std::uint64_t channel, double SensorNoise::*std) {
        const mask_t<T> on = mask_from_lanes<T>([&](int l) { return sensor(l).*std > 0; });
        if (none(on)) return;
        const Vec3<T> n = matrix_from_lanes<T, 3, 1>([&](int l) {
          const SensorNoise& s = sensor(l);
          return s.*std > 0 ? s.noise(channel, s.*std, k) : Vec3d(Vec3d::Zero());
        });
        to = where(on, Vec3<T>(to + n), to);
      };
      add(out.b, 1, &SensorNoise::position);
      add(out.v, 2, &SensorNoise::velocity);
      const mask_t<T> turn = mask_from_lanes<T>([&](int l) { return sensor(l).attitude > 0; });
      if (any(turn)) {
        const Mat3<T> E = matrix_from_lanes<T, 3, 3>([&](int l) {
          const SensorNoise& s = sensor(l);
          return s.attitude > 0 ? Mat3d(so3_exp(s.noise(3, s.attitude / std::sqrt(3.0), k))) : Mat3d(Mat3d::Identity());
        });
        out.R = where(turn, Mat3<T>(x.R * E), x.R);
      }
      add(out.Omega, 4, &SensorNoise::angular_velocity);
      return out;
    }
  }
  return m.pb().sensor.template measure<T>(x, k);
}

/// The closed loop's state across steps (controller memory, actuators, each lane's end) and
/// the step itself; a driver (fly) calls start, then per step control, actuate, its plant and
/// accept, then complete.
template <class T>
class StepKernel {
 public:
  StepKernel(const ClosedLoopModel<T>& model, RolloutWorkspace<T>& ws, bool reuse_predictions, RolloutEnds<T>& ends)
      : m_(model),
        pb_(model.pb()),
        ws_(fitting(ws, model.pb())),
        out_(ends),
        loop_(model, ws.ref),
        sensing_(pb_.sensor.enabled()),
        actuating_(false),
        fully_actuated_(pb_.options.coupling == Coupling::fully_actuated),
        actuators_(actuator_limits(model), trim(model), pb_.scenario.dt, ws.delay_line) {
    for (int l = 0; l < lane_traits<T>::lanes; ++l) actuating_ = actuating_ || m_.lane_pb(l).vehicle.actuators.any();
    mem_.reuse = reuse_predictions;
    mem_.carry.enabled = reuse_predictions;
    out_ = RolloutEnds<T>{};
  }

  long steps() const { return m_.steps; }
  const ClosedLoopModel<T>& model() const { return m_; }

  /// Before step 0: the reference finite, the initial state within the bounds. False: no lane runs.
  bool start(const RigidBodyState<T>& x0) {
    if (ws_.reference_non_finite >= 0) {
      out_.stop_reference(ws_.reference_non_finite);
      return false;
    }
    begin_row(ws_.rows[0], 0, 0.0, x0, ws_.ref[0]);
    out_.stop(!within_bounds(pb_, x0, ws_.ref[0].b), StatusCode::diverged, "initial state: ", kLeftBounds, 0, 0, 1);
    return any(out_.running);
  }

  /// Step k's law on the true state x: row k holds the state, the law's columns and the
  /// command (applied as commanded until actuate); lanes whose law fails or whose input or
  /// Lyapunov values are not finite stop. False: no lane runs.
  bool control(long k, const RigidBodyState<T>& x) {
    StepRecord<T>& row = ws_.rows[static_cast<size_t>(k)];
    begin_row(row, k, k * pb_.scenario.dt, x, ws_.ref[static_cast<size_t>(k)]);
    StepFailure<T> fail;
    mem_.running = out_.running;
    if (sensing_) {
      loop_.control(k, measured_state(m_, x, k), mem_, row, force_, F_, R1_, fail);
      if (!stop_failed(fail, k)) return false;
      loop_.rescore(k, x, row);  // V on the true state
      F_ = so3_exp(m_.dt * x.Omega);
      R1_ = x.R * F_;
    } else {
      loop_.control(k, x, mem_, row, force_, F_, R1_, fail);
      if (!stop_failed(fail, k)) return false;
    }
    row.f_applied = row.f;
    row.tau_applied = row.tau;
    row.clipped = mask_t<T>(false);
    using std::isfinite;
    out_.stop(!(finite_mask(row.tau) && finite_mask(force_)), StatusCode::diverged, "", "control input is not finite",
              k, k, k + 1);
    mask_t<T> finite = mask_t<T>(true);
    for (const FiniteField<T>& c : kFiniteFields<T>) finite = finite && isfinite(row.*c.field);
    if (!all(finite || !out_.running))  // rare: name the first field that is not finite, per lane
      for (const FiniteField<T>& c : kFiniteFields<T>)
        out_.stop(!isfinite(row.*c.field), StatusCode::non_finite, "", c.name, k, k, k + 1, " is not finite (overflow)");
    return any(out_.running);
  }

  /// Row k's command through the actuators: row k's applied columns, and the force along the
  /// true thrust axis (or φ) that the plant receives over [t_k, t_k+1).
  void actuate(long k, const RigidBodyState<T>& x) {
    if (!(actuating_ || sensing_)) return;  // the law's own force and torque, on the state it read
    StepRecord<T>& row = ws_.rows[static_cast<size_t>(k)];
    const Command<T> cmd{row.f, row.tau, row.phi};
    in_ = actuating_ ? actuators_.apply(k, cmd, fully_actuated_) : AppliedInput<T>{cmd, cmd, cmd, mask_t<T>(false)};
    row.f_applied = in_.mean.f;
    row.tau_applied = in_.mean.tau;
    row.clipped = in_.clipped;
    force_ = fully_actuated_ ? in_.mean.phi : Vec3<T>(in_.mean.f * x.R.col(2));
  }

  /// What a continuous-time plant holds over [t_k, t_k+1) (after actuate(k)).
  AppliedInput<T> held_input(long k) const {
    if (actuating_ || sensing_) return in_;
    const StepRecord<T>& row = ws_.rows[static_cast<size_t>(k)];
    const Command<T> cmd{row.f, row.tau, row.phi};
    return {cmd, cmd, cmd, mask_t<T>(false)};
  }

  /// The inputs of the LGVI step (15) after actuate(k): F_k, R_k F_k, the applied force
  /// (inertial) and torque (body).
  const Mat3<T>& F() const { return F_; }
  const Mat3<T>& R1() const { return R1_; }
  const Vec3<T>& force() const { return force_; }
  const Vec3<T>& torque(long k) const { return ws_.rows[static_cast<size_t>(k)].tau_applied; }

  /// x_{k+1} from the plant: lanes that leave the bounds stop there (row k+1 holds their
  /// state); the running lanes continue from it, x = x_{k+1}. False: no lane runs.
  bool accept(long k, RigidBodyState<T>& x, const RigidBodyState<T>& next) {
    const mask_t<T> advance = out_.running;
    out_.stop(!within_bounds(pb_, next, ws_.ref[static_cast<size_t>(k + 1)].b), StatusCode::diverged, "", kLeftBounds,
              k + 1, k + 1, k + 2);
    if (all(advance)) x = next;  // (a plain scalar always: it runs until here)
    else x = where_state(advance, next, x);
    if (none(out_.running)) {
      begin_row(ws_.rows[static_cast<size_t>(k + 1)], k + 1, (k + 1) * pb_.scenario.dt, x,
                ws_.ref[static_cast<size_t>(k + 1)]);
      return false;
    }
    return true;
  }

  /// The plant failed during step k (a solver; plain scalars): every lane ends there.
  void stop_solver(Status why, long step, long rows) { out_.stop_all(std::move(why), step, rows, rows); }

  /// The lanes still running completed every step.
  void complete() { out_.complete(m_.steps + 1); }

 private:
  /// Lanes whose law failed stop (state known: row k holds it). False: no lane runs.
  bool stop_failed(const StepFailure<T>& fail, long k) {
    if (any(fail.failed())) out_.stop_law(fail.status, fail.at, k, k, k + 1);
    return any(out_.running);
  }

  /// `ws`, after checking it was prepared for pb (throws std::logic_error: a caller's bug).
  static RolloutWorkspace<T>& fitting(RolloutWorkspace<T>& ws, const Problem& pb) {
    ws.require_fits(pb);
    return ws;
  }
  static std::array<const ActuatorLimits*, lane_traits<T>::lanes> actuator_limits(const ClosedLoopModel<T>& m) {
    std::array<const ActuatorLimits*, lane_traits<T>::lanes> a;
    for (int l = 0; l < lane_traits<T>::lanes; ++l) a[static_cast<size_t>(l)] = &m.lane_pb(l).vehicle.actuators;
    return a;
  }
  /// The command before the first one: the vehicle hovered before t = 0.
  static Command<T> trim(const ClosedLoopModel<T>& m) {
    Command<T> c;
    c.f = m.vehicle.m * m.vehicle.g;
    c.phi = Vec3<T>(T(0), T(0), c.f);
    return c;
  }

  const ClosedLoopModel<T>& m_;
  const Problem& pb_;
  RolloutWorkspace<T>& ws_;
  RolloutEnds<T>& out_;
  const ClosedLoop<T> loop_;
  ControllerMemory<T> mem_;
  bool sensing_, actuating_, fully_actuated_;
  ActuatorChain<T> actuators_;
  AppliedInput<T> in_;
  Vec3<T> force_;  // what the plant receives: the law's f R e3 (or φ), or the actuators'
  Mat3<T> F_;      // exp(Δt Ω_k^) of the true state
  Mat3<T> R1_;     // R_k F_k, R_{k+1} of (15)
};

/// The closed loop from x0 over the model's horizon: per step the kernel's law and actuators,
/// then `plant.step(k, x, kernel, next)`, which advances the true state by one step with the
/// input the kernel holds (false: the plant failed and stopped the kernel).
/// `plant.at_state(k, x)` sees every state the loop reaches.
template <class T, class Plant>
void fly(StepKernel<T>& kernel, const RigidBodyState<T>& x0, Plant& plant) {
  RigidBodyState<T> x = x0;
  if (!kernel.start(x)) return;
  const long N = kernel.steps();
  for (long k = 0;; ++k) {
    plant.at_state(k, x);
    if (!kernel.control(k, x)) return;
    if (k == N) break;
    kernel.actuate(k, x);
    RigidBodyState<T> next;
    if (!plant.step(k, x, kernel, next)) return;
    if (!kernel.accept(k, x, next)) return;
  }
  kernel.complete();
}

/// The discrete plant (15) with each lane's disturbances: the LGVI model.
template <class T>
struct LgviPlant {
  const ClosedLoopModel<T>& m;

  void at_state(long, const RigidBodyState<T>&) {}
  bool step(long k, const RigidBodyState<T>& x, const StepKernel<T>& kernel, RigidBodyState<T>& next) {
    const double t = k * m.pb().scenario.dt;
    const Vec3<T> fd = disturbance_at(m, true, t, k);
    const Vec3<T> td = disturbance_at(m, false, t, k);
    next = lgvi_step(m.vehicle, m.J_inv, m.dt, x, kernel.F(), kernel.R1(), kernel.force(), kernel.torque(k), fd, td);
    return true;
  }
};

}  // namespace ftstune
