#pragma once
// ftstune's controller as a C++ library: the discrete FTS laws (47) and (80), or the sampled
// continuous scheme (90)-(91), one step at a time, for a simulator or flight stack of your own.
// Public header: standard library types only (no Eigen, no internal header). Link
// ftstune::ftstune (find_package(ftstune)) or -lftstune (pkg-config ftstune).
//
// The controller keeps the rollout's prediction memory, so steps come in order: k = 0 starts a
// flight (and clears the memory), then k = 1, 2, ...; any other k is refused
// (StepStatus::order) and changes nothing. A failed step leaves the memory as it was: retry the
// same k or restart at 0. Stepping along a trajectory `ftstune simulate` wrote (its b, v, R, Ω)
// reproduces its f and tau columns bit for bit (a problem without [sensor] noise: the law reads
// your measurement, which the trajectory file does not hold). A successful step allocates nothing.

#include <array>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace ftstune::embed {

/// The measured state at step k: position b and velocity v (inertial, m, m/s, e3 down),
/// attitude R (body to inertial) row-major, body angular velocity Ω (rad/s).
struct State {
  std::array<double, 3> b{}, v{};
  std::array<double, 9> R{1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::array<double, 3> Omega{};
};

/// What the law commands over [t_k, t_k+1): the thrust f (N; the force on the vehicle is
/// −f R e3, e3 pointing down, so f > 0 lifts) and the body torque τ (N m), eq (15).
struct Command {
  double f = 0;
  std::array<double, 3> tau{};
};

/// The caller's reference on the controller's grid t_j = j dt: step k reads b_d at
/// t_k .. t_k+4 (the discrete errors of step k and of its predictions at k+1, k+2), v_d, a_d
/// and the heading b1c at t_k .. t_k+2 (has_heading false: the problem's options.heading).
struct ReferenceWindow {
  std::array<std::array<double, 3>, 5> b{};
  std::array<std::array<double, 3>, 3> v{}, a{};
  std::array<std::array<double, 3>, 3> heading{};
  bool has_heading = false;
};

/// The law's quantities at the last successful step (the columns of simulate's trajectory).
struct Diagnostics {
  long k = -1;
  std::array<double, 3> bd{}, vd{};  // the reference b_d(t_k), v_d(t_k) the step tracked
  std::array<double, 3> phi{};     // the position law's force vector (N, inertial)
  std::array<double, 9> Rd{};      // desired attitude R_d,k, row-major
  std::array<double, 3> Omegad{};  // desired angular velocity Ω_d,k
  std::array<double, 3> omega{};   // angular velocity error (9)
  std::array<double, 3> psi{};     // ψ_k (63) (continuous scheme: Ψ (92))
  double V_pos = 0, V_l = 0, V_psi = 0, V_morse = 0, V_ct = 0, Phi = 0, att_err = 0;
};

/// A step's outcome; the values are the C API's status codes (ftstune/controller.h).
enum class StepStatus : int {
  ok = 0,
  argument = 1,    // a moved-from controller
  state = 2,       // the measured state is not finite, or R is not a rotation
  order = 3,       // k out of order
  horizon = 4,     // k outside 0 .. N of the problem's reference
  law = 5,         // the law is undefined at this state
  not_finite = 6,  // the law's output overflowed
  reference = 7,   // the caller's reference window is not finite, or a heading is zero
};

enum class Scheme { discrete, continuous };

/// A problem file, its overrides (--set's "section.key=value") or the vehicle's plant or gains
/// that cannot make a controller: the message names the key and the rule, as the CLI's.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The vehicle as the laws model it (the problem file's [plant]).
struct Vehicle {
  double m = 4;                                                   // kg
  double g = 9.81;                                                // m/s²
  std::array<double, 9> J{0.0820, 0, 0, 0, 0.0845, 0, 0, 0, 0.1377};  // kg m², row-major, SPD
};

/// The discrete scheme's gains (the problem file's [discrete]; the rules are its keys').
struct DiscreteGains {
  double p = 1.2;
  std::array<double, 9> P{4, 0, 0, 0, 4, 0, 0, 0, 4};
  double beta = 0.01, kappa = 0.009, kl = 0.01, Gamma = 0.1;
  std::array<double, 3> K{1.5, 1.25, 1.0};
  double kp = 1.5;
};

class Controller {
 public:
  /// From a problem file (the CLI's loader and checks) with optional --set overrides.
  explicit Controller(const std::string& problem_path, const std::vector<std::string>& overrides = {},
                      Scheme scheme = Scheme::discrete);
  /// From a vehicle, the discrete gains and the time step dt (s): the paper's defaults for
  /// everything else (options, heading e1). It has no reference of its own: step with a
  /// ReferenceWindow.
  Controller(const Vehicle& vehicle, const DiscreteGains& gains, double dt);
  ~Controller();
  Controller(Controller&&) noexcept;
  Controller& operator=(Controller&&) noexcept;
  Controller(const Controller&) = delete;
  Controller& operator=(const Controller&) = delete;

  /// Step k on the measured state with the problem's reference.
  StepStatus step(long k, const State& x, Command& out);
  /// Step k on the measured state with the caller's reference window.
  StepStatus step(long k, const State& x, const ReferenceWindow& ref, Command& out);

  /// The last successful step's quantities.
  const Diagnostics& diagnostics() const;
  /// The last failed step's message ("" after a success). A moved-from controller refuses
  /// every step (StepStatus::argument).
  const char* error() const;
  /// N = tf / dt of the problem's reference (0: a controller built from gains), and dt (s).
  long steps() const;
  double dt() const;
  /// Forgets every step: the next must be k = 0.
  void reset();

  struct Impl;  // (embed/controller.cpp)

 private:
  friend struct Impl;
  explicit Controller(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// The library's version, "MAJOR.MINOR.PATCH".
const char* version();

}  // namespace ftstune::embed
