// Flies ftstune's discrete FTS controller (ftstune/controller.hpp), built from a vehicle and
// gains (no problem file), against a plant of our own (the Lie group variational integrator,
// as fly.c) along a reference of our own: a horizontal circle of radius 1 m at 2 m altitude,
// one turn in 8 s, heading along the velocity. Prints the final tracking errors.
#include <array>
#include <cmath>
#include <cstdio>

#include <ftstune/controller.hpp>

namespace {
using Vec = std::array<double, 3>;
using Mat = std::array<double, 9>;  // row-major

Mat so3_exp(const Vec& w) {
  const double th = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
  const double a = th > 1e-8 ? std::sin(th) / th : 1 - th * th / 6;
  const double b = th > 1e-8 ? (1 - std::cos(th)) / (th * th) : 0.5 - th * th / 24;
  const Mat W{0, -w[2], w[1], w[2], 0, -w[0], -w[1], w[0], 0};
  Mat E{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double w2 = 0;
      for (int l = 0; l < 3; ++l) w2 += W[3 * i + l] * W[3 * l + j];
      E[3 * i + j] = (i == j ? 1.0 : 0.0) + a * W[3 * i + j] + b * w2;
    }
  return E;
}

// the mission: b_d(t) = (cos ωt, sin ωt, −2) (e3 down: altitude 2 m), its velocity and acceleration
constexpr double kOmega = 2 * M_PI / 8;
Vec bd(double t) { return {std::cos(kOmega * t), std::sin(kOmega * t), -2.0}; }
Vec vd(double t) { return {-kOmega * std::sin(kOmega * t), kOmega * std::cos(kOmega * t), 0.0}; }
Vec ad(double t) { return {-kOmega * kOmega * std::cos(kOmega * t), -kOmega * kOmega * std::sin(kOmega * t), 0.0}; }
}  // namespace

int main() {
  using namespace ftstune::embed;
  const Vehicle vehicle;  // the paper's quadrotor: m = 4 kg, J = diag(0.0820, 0.0845, 0.1377)
  DiscreteGains gains;    // the paper's gains
  const double dt = 0.01, tf = 8.0;
  try {
    Controller c(vehicle, gains, dt);
    State x;
    x.b = {1.0, 0.5, -1.5};            // off the circle,
    x.R = {0, -1, 0, 1, 0, 0, 0, 0, 1};  // level, facing +y (along the circle's first velocity)
    const long N = std::lround(tf / dt);
    for (long k = 0; k <= N; ++k) {
      ReferenceWindow w;
      for (int i = 0; i < 5; ++i) w.b[i] = bd((k + i) * dt);
      for (int i = 0; i < 3; ++i) {
        const double t = (k + i) * dt;
        w.v[i] = vd(t);
        w.a[i] = ad(t);
        const Vec h = vd(t);  // face along the velocity
        const double n = std::hypot(h[0], h[1]);
        w.heading[i] = {h[0] / n, h[1] / n, 0.0};
      }
      w.has_heading = true;
      Command u;
      if (c.step(k, x, w, u) != StepStatus::ok) {
        std::fprintf(stderr, "fly_cpp: %s\n", c.error());
        return 1;
      }
      if (k == N) break;
      // our plant: one LGVI step (15)
      const Mat F = so3_exp({dt * x.Omega[0], dt * x.Omega[1], dt * x.Omega[2]});
      Mat Rn{};
      Vec FtJW{};
      for (int i = 0; i < 3; ++i) {
        x.b[i] += dt * x.v[i];
        x.v[i] += dt * ((i == 2 ? vehicle.g : 0.0) - u.f * x.R[3 * i + 2] / vehicle.m);
        for (int j = 0; j < 3; ++j) {
          for (int l = 0; l < 3; ++l) Rn[3 * i + j] += x.R[3 * i + l] * F[3 * l + j];
          FtJW[i] += F[3 * j + i] * vehicle.J[4 * j] * x.Omega[j];
        }
      }
      x.R = Rn;
      for (int i = 0; i < 3; ++i) x.Omega[i] = (FtJW[i] + dt * u.tau[i]) / vehicle.J[4 * i];
    }
    const Vec e{x.b[0] - bd(tf)[0], x.b[1] - bd(tf)[1], x.b[2] - bd(tf)[2]};
    std::printf("fly_cpp: a 1 m circle, %ld steps of %g s: final position error %.6e m, attitude error %.6e rad\n", N, dt,
                std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]), c.diagnostics().att_err);
  } catch (const Error& e) {
    std::fprintf(stderr, "fly_cpp: %s\n", e.what());
    return 1;
  }
  return 0;
}
