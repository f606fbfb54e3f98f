/* ftstune's controller as a C library: the discrete FTS laws (47) and (80) (or, opened with
   ftstune_controller_open_with, the sampled continuous scheme (90)-(91)) one step at a time, for
   a simulator or flight stack of your own.
   Link with -lftstune (pkg-config --cflags --libs ftstune, or find_package(ftstune) in CMake).

   The controller keeps the rollout's prediction memory: steps come in order, k = 0, 1, 2, ...
   (k = 0 starts a new flight and clears the memory). A step that is neither 0 nor one more than
   the last step that succeeded returns FTSTUNE_ERROR_ORDER and changes nothing. A step that fails
   leaves the memory as it was before it: the next call may retry the same k or restart at 0.
   A successful step allocates nothing. */
#ifndef FTSTUNE_CONTROLLER_H
#define FTSTUNE_CONTROLLER_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Status codes of ftstune_controller_step and ftstune_controller_step_reference. */
enum {
  FTSTUNE_OK = 0,
  FTSTUNE_ERROR_ARGUMENT = 1, /* a NULL pointer where a value is required */
  FTSTUNE_ERROR_STATE = 2,    /* the measured state is not finite, or R is not a rotation */
  FTSTUNE_ERROR_ORDER = 3,    /* k out of order (see above) */
  FTSTUNE_ERROR_HORIZON = 4,  /* k outside 0 .. N of the problem's reference (N = tf / dt) */
  FTSTUNE_ERROR_LAW = 5,      /* the law is undefined at this state (the rollout's message) */
  FTSTUNE_ERROR_NOT_FINITE = 6, /* the law's output overflowed */
  FTSTUNE_ERROR_REFERENCE = 7 /* the caller's reference window is not finite, or its heading is zero */
};

typedef struct ftstune_controller ftstune_controller;

/* NULL on failure; the message (the CLI's, naming key and rule) is written to err. */
ftstune_controller* ftstune_controller_open(const char* problem_path, char* err, size_t err_len);

enum { FTSTUNE_SCHEME_DISCRETE = 0, FTSTUNE_SCHEME_CONTINUOUS = 1 };

/* As ftstune_controller_open, with n_overrides "section.key=value" overrides applied as the
   CLI's --set (overrides may be NULL when n_overrides is 0) and the scheme: the discrete laws
   (47), (80), or the sampled continuous scheme (90), (91). */
ftstune_controller* ftstune_controller_open_with(const char* problem_path, const char* const* overrides,
                                                 size_t n_overrides, int scheme, char* err, size_t err_len);

/* state: b[3], v[3], R[9] row-major, Omega[3]; the discrete FTS laws (47), (80) with the problem's
   reference at step k; returns 0, or a non-zero status code with ftstune_controller_error() set.
   (A controller opened with FTSTUNE_SCHEME_CONTINUOUS steps the continuous laws instead.) */
int ftstune_controller_step(ftstune_controller* c, long k, const double state[18], double* f, double tau[3]);

/* The reference from the caller instead of the problem's trajectory, sampled on the controller's
   time grid t_j = j dt. The law at step k reads b_d at t_k .. t_{k+4} (the discrete position
   errors (33) of step k and of the predictions at k+1 and k+2), v_d and a_d at t_k .. t_{k+2}, and
   the heading b1c at t_k .. t_{k+2}. */
typedef struct ftstune_reference {
  double b[5][3];       /* b_d(t_{k+i}), i = 0..4 (m, inertial, e3 down) */
  double v[3][3];       /* v_d(t_{k+i}), i = 0..2 (m/s): the continuous scheme's law, V_ct */
  double a[3][3];       /* a_d(t_{k+i}), i = 0..2 (m/s^2): the continuous scheme's law */
  double heading[3][3]; /* b1c(t_{k+i}), i = 0..2: any vector not along the thrust axis; */
  int has_heading;      /* 0: ignore `heading`, use the problem's options.heading */
} ftstune_reference;

/* Step k with the caller's reference window; the same order rule and status codes as
   ftstune_controller_step, no horizon. */
int ftstune_controller_step_reference(ftstune_controller* c, long k, const double state[18],
                                      const ftstune_reference* ref, double* f, double tau[3]);

/* What the last successful step computed besides f and tau. */
typedef struct ftstune_diagnostics {
  long k;             /* the step */
  double bd[3];       /* the reference b_d(t_k) the step tracked (m) */
  double vd[3];       /* v_d(t_k) (m/s) */
  double phi[3];      /* the position law's force vector (N, inertial) */
  double Rd[9];       /* desired attitude R_d,k, row-major */
  double Omegad[3];   /* desired angular velocity Omega_d,k (rad/s, body) */
  double omega[3];    /* angular velocity error (9) */
  double psi[3];      /* psi_k (63); the continuous scheme: Psi (92) */
  double V_pos;       /* (35) */
  double V_l;         /* (46) */
  double V_psi;       /* (1/2) psi^T J psi */
  double V_morse;     /* k_p <I - Q, K> */
  double V_ct;        /* the continuous scheme's translational V */
  double Phi;         /* (69), the discrete scheme */
  double att_err;     /* (96), rad */
} ftstune_diagnostics;

/* 0, or FTSTUNE_ERROR_ARGUMENT (NULL pointers, or no step has succeeded yet). */
int ftstune_controller_diagnostics(const ftstune_controller* c, ftstune_diagnostics* out);

/* The number N of steps of the problem's horizon (tf / dt) and its time step dt (s). */
long ftstune_controller_steps(const ftstune_controller* c);
double ftstune_controller_dt(const ftstune_controller* c);

/* The message of the last failed call ("" after a successful one). */
const char* ftstune_controller_error(const ftstune_controller* c);
void ftstune_controller_close(ftstune_controller* c);

/* The library's version, "MAJOR.MINOR.PATCH". */
const char* ftstune_version(void);

#ifdef __cplusplus
}
#endif

#endif /* FTSTUNE_CONTROLLER_H */
