/* Steps the C ABI (ftstune/controller.h) along a trajectory `ftstune simulate` wrote, reading
   each row's b, v, R, Omega, and requires every row's f and tau bit for bit.
     replay_c PROBLEM TRAJECTORY_CSV
   Exit 0: every row matches; 1: a mismatch or a failed step (printed). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ftstune/controller.h"

enum { MAX_COLS = 128 };
static const char* wanted[] = {"b_x", "b_y", "b_z", "v_x", "v_y", "v_z", "R_11", "R_12", "R_13", "R_21", "R_22", "R_23",
                               "R_31", "R_32", "R_33", "Omega_x", "Omega_y", "Omega_z", "f", "tau_x", "tau_y", "tau_z"};
enum { NWANTED = sizeof wanted / sizeof wanted[0] };

int main(int argc, char** argv) {
  if (argc != 3) {
    fprintf(stderr, "usage: replay_c PROBLEM TRAJECTORY_CSV\n");
    return 2;
  }
  char err[512];
  ftstune_controller* c = ftstune_controller_open(argv[1], err, sizeof err);
  if (!c) {
    fprintf(stderr, "replay_c: %s\n", err);
    return 1;
  }
  FILE* in = fopen(argv[2], "r");
  if (!in) {
    perror(argv[2]);
    return 1;
  }
  static char line[1 << 16];
  int col[NWANTED];
  if (!fgets(line, sizeof line, in)) return 1;
  {
    int n = 0;
    for (int w = 0; w < NWANTED; ++w) col[w] = -1;
    for (char* tok = strtok(line, ",\n"); tok; tok = strtok(NULL, ",\n"), ++n)
      for (int w = 0; w < NWANTED; ++w)
        if (strcmp(tok, wanted[w]) == 0) col[w] = n;
    for (int w = 0; w < NWANTED; ++w)
      if (col[w] < 0) {
        fprintf(stderr, "replay_c: no column %s\n", wanted[w]);
        return 1;
      }
  }
  long k = 0, mismatches = 0;
  for (; fgets(line, sizeof line, in); ++k) {
    double v[MAX_COLS];
    int n = 0;
    for (char* p = line; n < MAX_COLS; ++n) {
      v[n] = strtod(p, &p);
      if (*p != ',') break;
      ++p;
    }
    double state[18], want[4];
    for (int w = 0; w < 18; ++w) state[w] = v[col[w]];
    for (int w = 0; w < 4; ++w) want[w] = v[col[18 + w]];
    double f, tau[3];
    const int rc = ftstune_controller_step(c, k, state, &f, tau);
    if (rc != FTSTUNE_OK) {
      fprintf(stderr, "replay_c: step %ld: status %d: %s\n", k, rc, ftstune_controller_error(c));
      return 1;
    }
    const double got[4] = {f, tau[0], tau[1], tau[2]};
    if (memcmp(got, want, sizeof got) != 0) {
      if (mismatches++ < 5)
        fprintf(stderr, "replay_c: step %ld: f, tau = %.17g %.17g %.17g %.17g, the trajectory's %.17g %.17g %.17g %.17g\n",
                k, got[0], got[1], got[2], got[3], want[0], want[1], want[2], want[3]);
    }
  }
  fclose(in);
  ftstune_diagnostics d;
  if (k > 0 && ftstune_controller_diagnostics(c, &d) != FTSTUNE_OK) return 1;
  ftstune_controller_close(c);
  if (k == 0) {
    fprintf(stderr, "replay_c: no rows\n");
    return 1;
  }
  if (mismatches) {
    fprintf(stderr, "replay_c: %ld of %ld rows differ\n", mismatches, k);
    return 1;
  }
  printf("replay_c: %ld rows, f and tau bit for bit (last step %ld, V_psi %.3e)\n", k, d.k, d.V_psi);
  return 0;
}
