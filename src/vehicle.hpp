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

/// The input the plant receives over [t_k, t_k+1): its mean (for the impulses of (15)),
/// and for a continuous-time plant the held command c and the lag's state a_k at t_k, so
/// that a(t_k + s) = c + (a_k − c) e^{−s/τ_m} exactly.
template <class T>
struct AppliedInput {
  Command<T> mean, hold, start;
  bool clipped = false;  // saturation changed the command
};

/// Delay line, saturation and lag between the law and the plant.
template <class T>
class ActuatorChain {
 public:
  /// `line` holds delay_steps + 1 commands (the workspace's, allocated once).
  ActuatorChain(const ActuatorLimits& lim, const Command<T>& trim, double dt, std::vector<Command<T>>& line)
      : lim_(lim), trim_(trim), state_(trim), line_(line) {
    line_.assign(static_cast<size_t>(lim.delay_steps) + 1, trim);
    if (lim.motor_tau > 0) {
      decay_ = std::exp(-dt / lim.motor_tau);
      mean_gain_ = lim.motor_tau / dt * (1 - decay_);
    }
  }

  /// The command computed at step k goes in; the input applied over [t_k, t_k+1) comes out
  /// (the one computed at k − d, saturated, through the lag); `fully_actuated` saturates |φ|.
  AppliedInput<T> apply(long k, const Command<T>& cmd, bool fully_actuated) {
    using std::abs;
    using std::sqrt;
    const size_t n = line_.size();
    line_[static_cast<size_t>(k) % n] = cmd;
    AppliedInput<T> out;
    Command<T> c = k >= lim_.delay_steps ? line_[static_cast<size_t>(k - lim_.delay_steps) % n] : trim_;
    // saturation
    if (lim_.thrust_min || lim_.thrust_max) {
      const T lo = T(lim_.thrust_min.value_or(-HUGE_VAL)), hi = T(lim_.thrust_max.value_or(HUGE_VAL));
      if (fully_actuated) {
        const T norm = sqrt(c.phi.squaredNorm());
        const T clipped = norm < lo ? lo : norm > hi ? hi : norm;
        if (clipped != norm && norm > T(0)) {
          c.phi *= clipped / norm;
          out.clipped = true;
        }
      }
      const T f = c.f < lo ? lo : c.f > hi ? hi : c.f;
      if (f != c.f) out.clipped = true;
      c.f = f;
    }
    if (lim_.torque_max)
      for (int i = 0; i < 3; ++i) {
        const T m = T((*lim_.torque_max)(i));
        const T t = c.tau(i) < -m ? T(-m) : c.tau(i) > m ? m : c.tau(i);
        if (t != c.tau(i)) out.clipped = true;
        c.tau(i) = t;
      }
    out.hold = c;
    out.start = lim_.motor_tau > 0 ? state_ : c;
    // lag: the mean over the step, then the state at its end
    if (lim_.motor_tau > 0) {
      out.mean.f = c.f + (state_.f - c.f) * T(mean_gain_);
      out.mean.tau = c.tau + (state_.tau - c.tau) * T(mean_gain_);
      out.mean.phi = c.phi + (state_.phi - c.phi) * T(mean_gain_);
      state_.f = c.f + (state_.f - c.f) * T(decay_);
      state_.tau = c.tau + (state_.tau - c.tau) * T(decay_);
      state_.phi = c.phi + (state_.phi - c.phi) * T(decay_);
    } else {
      out.mean = c;
    }
    return out;
  }


 private:
  ActuatorLimits lim_;
  Command<T> trim_, state_;
  std::vector<Command<T>>& line_;
  double decay_ = 0, mean_gain_ = 1;
};

}  // namespace ftstune
