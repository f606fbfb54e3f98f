#pragma once
// The vehicle that flies, when it is not the model the laws were designed on: its mass and
// inertia ([vehicle] m, J; [plant] is the model the laws and their predictions use), its
// actuators (saturation, a first-order lag, a computation delay) and the sensors the laws
// read ([sensor]: additive noise). Everything is off by default: then the vehicle is the
// model, the command is applied as computed and the laws read the true state, bit for bit.
//
// Between the law and the plant, per step k (ActuatorChain):
//   delay:      the command computed at k is applied at k + d (before the first command,
//               the trim: f = m g of the model, τ = 0, φ = m g e3)
//   saturation: f clipped to [thrust_min, thrust_max] (|φ| for the fully actuated
//               diagnostic), each τ_i to [−torque_max_i, torque_max_i]
//   lag:        ȧ = (c − a)/τ_m for thrust and torque (the actuator state a starts at the
//               trim), held command c over [t_k, t_k+1): exactly
//                 a_{k+1} = c + (a_k − c) e^{−Δt/τ_m},
//               and the LGVI plant (15), whose inputs are impulses over the step, receives
//               their mean  c + (a_k − c)(τ_m/Δt)(1 − e^{−Δt/τ_m})

#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

#include "src/gains.hpp"
#include "src/random.hpp"
#include "src/so3.hpp"

namespace ftstune {

struct ActuatorLimits {
  std::optional<double> thrust_min, thrust_max;  // N
  std::optional<Vec3d> torque_max;               // N m per body axis
  double motor_tau = 0;                          // s: first-order lag time constant (0: none)
  long delay_steps = 0;                          // input computed at k applied at k + d

  bool saturates() const { return thrust_min || thrust_max || torque_max; }
  bool any() const { return saturates() || motor_tau > 0 || delay_steps > 0; }
};

/// [vehicle]: what differs from the model; absent values are the model's.
struct VehicleSpec {
  std::optional<double> m;   // kg
  std::optional<Mat3d> J;    // kg m²
  ActuatorLimits actuators;
};

/// [sensor]: additive noise on what the laws read (standard deviations), drawn from
/// (seed, step, channel) alone. The attitude noise is a rotation exp(r^) with r ~ N(0, σ²/3 I),
/// so σ is the RMS angle (rad); R_measured = R exp(r^).
struct SensorNoise {
  double position = 0, velocity = 0, attitude = 0, angular_velocity = 0;  // m, m/s, rad, rad/s
  std::uint64_t seed = 0;

  bool enabled() const { return position > 0 || velocity > 0 || attitude > 0 || angular_velocity > 0; }

  /// The state the laws read at step k.
  template <class T, class State>
  State measure(const State& x, long k) const {
    State m = x;
    if (position > 0) m.b += noise(1, position, k).template cast<T>();
    if (velocity > 0) m.v += noise(2, velocity, k).template cast<T>();
    if (attitude > 0) m.R = Mat3<T>(x.R * so3_exp(noise(3, attitude / std::sqrt(3.0), k)).template cast<T>());
    if (angular_velocity > 0) m.Omega += noise(4, angular_velocity, k).template cast<T>();
    return m;
  }

  /// Three independent N(0, std²) draws of one channel at step k.
  Vec3d noise(std::uint64_t channel, double std, long k) const {
    CounterRng rng(seed, channel, static_cast<std::uint64_t>(k));
    const double a = rng.normal(), b = rng.normal(), c = rng.normal();
    return std * Vec3d(a, b, c);
  }
};

/// What the law commands at step k: thrust magnitude, body torque, and the force vector φ
/// (applied itself by the fully actuated diagnostic plant).
template <class T>
struct Command {
  T f = T(0);
  Vec3<T> tau = Vec3<T>::Zero();
  Vec3<T> phi = Vec3<T>::Zero();
};

/// Lane-wise choice of a command (a plain scalar: m ? a : b).
template <class T>
Command<T> where_command(const mask_t<T>& m, const Command<T>& a, const Command<T>& b) {
  if (all(m)) return a;
  if (none(m)) return b;
  return {where(m, a.f, b.f), where(m, a.tau, b.tau), where(m, a.phi, b.phi)};
}

/// The input the plant receives over [t_k, t_k+1): its mean (for the impulses of (15)),
/// and for a continuous-time plant the held command c and the lag's state a_k at t_k, so
/// that a(t_k + s) = c + (a_k − c) e^{−s/τ_m} exactly.
template <class T>
struct AppliedInput {
  Command<T> mean, hold, start;
  mask_t<T> clipped = mask_t<T>(false);  // saturation changed the command (per lane)
};

/// Delay line, saturation and lag between the law and the plant. For a lane type each lane has
/// its own limits and lag (absent limits clip nothing: ±∞ bounds change no bit); the delay is
/// one for all lanes.
template <class T>
class ActuatorChain {
 public:
  static constexpr int W = lane_traits<T>::lanes;

  /// `line` holds delay_steps + 1 commands (the workspace's, allocated once).
  ActuatorChain(const ActuatorLimits& lim, const Command<T>& trim, double dt, std::vector<Command<T>>& line)
      : ActuatorChain(same_for_all(lim), trim, dt, line) {}
  /// lanes[l]: lane l's limits; every lane's delay_steps must be lanes[0]'s.
  ActuatorChain(const std::array<const ActuatorLimits*, W>& lanes, const Command<T>& trim, double dt,
                std::vector<Command<T>>& line)
      : delay_(lanes[0]->delay_steps), trim_(trim), state_(trim), line_(line) {
    line_.assign(static_cast<size_t>(delay_) + 1, trim);
    for (const ActuatorLimits* l : lanes) {
      thrust_limited_ = thrust_limited_ || l->thrust_min || l->thrust_max;
      torque_limited_ = torque_limited_ || l->torque_max;
      lagged_any_ = lagged_any_ || l->motor_tau > 0;
    }
    auto lim = [&](int l) -> const ActuatorLimits& { return *lanes[static_cast<size_t>(l)]; };
    thrust_lane_ = mask_from_lanes<T>([&](int l) { return lim(l).thrust_min || lim(l).thrust_max; });
    lo_ = from_lanes<T>([&](int l) { return lim(l).thrust_min.value_or(-HUGE_VAL); });
    hi_ = from_lanes<T>([&](int l) { return lim(l).thrust_max.value_or(HUGE_VAL); });
    torque_lane_ = mask_from_lanes<T>([&](int l) { return bool(lim(l).torque_max); });
    for (int i = 0; i < 3; ++i)
      torque_max_(i) = from_lanes<T>([&](int l) { return lim(l).torque_max ? (*lim(l).torque_max)(i) : HUGE_VAL; });
    lagged_ = mask_from_lanes<T>([&](int l) { return lim(l).motor_tau > 0; });
    // the lag over one step, exactly: a_{k+1} = c + (a_k − c) e^{−Δt/τ_m}, and its mean
    decay_ = from_lanes<T>([&](int l) { return lim(l).motor_tau > 0 ? std::exp(-dt / lim(l).motor_tau) : 0.0; });
    mean_gain_ = from_lanes<T>([&](int l) {
      const double tau = lim(l).motor_tau;
      return tau > 0 ? tau / dt * (1 - std::exp(-dt / tau)) : 1.0;
    });
  }

  /// The command computed at step k goes in; the input applied over [t_k, t_k+1) comes out
  /// (the one computed at k − d, saturated, through the lag); `fully_actuated` saturates |φ|.
  AppliedInput<T> apply(long k, const Command<T>& cmd, bool fully_actuated) {
    using std::sqrt;
    const size_t n = line_.size();
    line_[static_cast<size_t>(k) % n] = cmd;
    AppliedInput<T> out;
    Command<T> c = k >= delay_ ? line_[static_cast<size_t>(k - delay_) % n] : trim_;
    // saturation
    if (thrust_limited_) {
      if (fully_actuated) {
        const T norm = sqrt(c.phi.squaredNorm());
        const T clipped = where(norm < lo_, lo_, where(norm > hi_, hi_, norm));
        const mask_t<T> scale = clipped != norm && norm > T(0);
        if (any(scale)) {
          c.phi = where(scale, Vec3<T>(c.phi * (clipped / norm)), c.phi);
          out.clipped = out.clipped || scale;
        }
      }
      const T f = where(c.f < lo_, lo_, where(c.f > hi_, hi_, c.f));
      out.clipped = out.clipped || (thrust_lane_ && f != c.f);
      c.f = f;
    }
    if (torque_limited_)
      for (int i = 0; i < 3; ++i) {
        const T m = torque_max_(i);
        const T t = where(c.tau(i) < -m, T(-m), where(c.tau(i) > m, m, c.tau(i)));
        out.clipped = out.clipped || (torque_lane_ && t != c.tau(i));
        c.tau(i) = t;
      }
    out.hold = c;
    out.start = c;
    out.mean = c;
    // lag: the mean over the step, then the state at its end
    if (lagged_any_) {
      out.start = where_command(lagged_, state_, c);
      Command<T> mean;
      mean.f = c.f + (state_.f - c.f) * mean_gain_;
      mean.tau = c.tau + (state_.tau - c.tau) * mean_gain_;
      mean.phi = c.phi + (state_.phi - c.phi) * mean_gain_;
      out.mean = where_command(lagged_, mean, c);
      state_.f = c.f + (state_.f - c.f) * decay_;
      state_.tau = c.tau + (state_.tau - c.tau) * decay_;
      state_.phi = c.phi + (state_.phi - c.phi) * decay_;
    }
    return out;
  }

 private:
  static std::array<const ActuatorLimits*, W> same_for_all(const ActuatorLimits& lim) {
    std::array<const ActuatorLimits*, W> a;
    a.fill(&lim);
    return a;
  }

  long delay_;
  bool thrust_limited_ = false, torque_limited_ = false, lagged_any_ = false;  // in some lane
  mask_t<T> thrust_lane_, torque_lane_, lagged_;                               // per lane
  T lo_, hi_, decay_, mean_gain_;
  Vec3<T> torque_max_;
  Command<T> trim_, state_;
  std::vector<Command<T>>& line_;
};

}  // namespace ftstune
