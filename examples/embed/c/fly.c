/* Flies ftstune's discrete FTS controller (ftstune/controller.h) against a plant of our own: a
   rigid body of mass m and inertia J, advanced by the Lie group variational integrator
       b+ = b + dt v,   v+ = v + dt g e3 - dt f R e3 / m,   R+ = R exp(dt Omega^),
       Omega+ = J^-1 (exp(dt Omega^)^T J Omega + dt tau)          (e3 down)
   for the problem's horizon, and prints the final tracking errors.
     fly_c [PROBLEM]   */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <ftstune/controller.h>

#ifndef FTSTUNE_DEFAULT_PROBLEM
#define FTSTUNE_DEFAULT_PROBLEM "problems/paper-helix.toml"
#endif

/* our vehicle: the paper's quadrotor (m, J diagonal) */
static const double m = 4.0, g = 9.81, J[3] = {0.0820, 0.0845, 0.1377};

/* exp(w^) by Rodrigues' formula, row-major */
static void so3_exp(const double w[3], double E[9]) {
  const double th = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
  const double a = th > 1e-8 ? sin(th) / th : 1.0 - th * th / 6.0;
  const double b = th > 1e-8 ? (1.0 - cos(th)) / (th * th) : 0.5 - th * th / 24.0;
  const double W[9] = {0, -w[2], w[1], w[2], 0, -w[0], -w[1], w[0], 0};
  double W2[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      W2[3 * i + j] = 0;
      for (int l = 0; l < 3; ++l) W2[3 * i + j] += W[3 * i + l] * W[3 * l + j];
    }
  for (int i = 0; i < 9; ++i) E[i] = (i % 4 == 0 ? 1.0 : 0.0) + a * W[i] + b * W2[i];
}

int main(int argc, char** argv) {
  const char* problem = argc > 1 ? argv[1] : FTSTUNE_DEFAULT_PROBLEM;
  char err[512];
  ftstune_controller* c = ftstune_controller_open(problem, err, sizeof err);
  if (!c) {
    fprintf(stderr, "fly_c: %s\n", err);
    return 1;
  }
  const long N = ftstune_controller_steps(c);
  const double dt = ftstune_controller_dt(c);
  /* the state: b, v, R (row-major), Omega; starting 1 m off the helix's start, level */
  double x[18] = {1, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
  ftstune_diagnostics d;
  for (long k = 0; k <= N; ++k) {
    double f, tau[3];
    const int rc = ftstune_controller_step(c, k, x, &f, tau);
    if (rc != FTSTUNE_OK) {
      fprintf(stderr, "fly_c: step %ld: %s\n", k, ftstune_controller_error(c));
      ftstune_controller_close(c);
      return 1;
    }
    ftstune_controller_diagnostics(c, &d);
    if (k == N) break;
    double *b = x, *v = x + 3, *R = x + 6, *W = x + 15, F[9], Rn[9], JW[3], FtJW[3];
    for (int i = 0; i < 3; ++i) {
      b[i] += dt * v[i];
      v[i] += dt * ((i == 2 ? g : 0.0) - f * R[3 * i + 2] / m);
      JW[i] = J[i] * W[i];
    }
    so3_exp((double[3]){dt * W[0], dt * W[1], dt * W[2]}, F);
    for (int i = 0; i < 3; ++i) {
      FtJW[i] = 0;
      for (int j = 0; j < 3; ++j) {
        Rn[3 * i + j] = 0;
        for (int l = 0; l < 3; ++l) Rn[3 * i + j] += R[3 * i + l] * F[3 * l + j];
        FtJW[i] += F[3 * j + i] * JW[j];
      }
    }
    memcpy(R, Rn, sizeof Rn);
    for (int i = 0; i < 3; ++i) W[i] = (FtJW[i] + dt * tau[i]) / J[i];
  }
  const double e[3] = {x[0] - d.bd[0], x[1] - d.bd[1], x[2] - d.bd[2]};
  printf("fly_c: %s, %ld steps of %g s: final position error %.6e m, attitude error %.6e rad\n", problem, N, dt,
         sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]), d.att_err);
  ftstune_controller_close(c);
  return 0;
}
