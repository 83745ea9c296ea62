/* A stance with the derivatives of its outputs along directions of the parameters (footsim_run_sens).
 *
 * Only a loop: the generated footsim_step_dir_MODE_fast_lanes carries one forward directional
 * derivative per lane (the same step's primal in every lane, bit for bit footsim_run's: no
 * contraction, the same sin and cos), FS_LANES directions per pass over the stance. Arrays are
 * column-major: DP: np x ndir (direction j is DP + j np), X: 4 x (n + 1), Y: ny x n,
 * dY: ny x ndir x n. The derivatives start at zero (exact when the seed does not depend on p, as at
 * a heel strike without force, where theta2 = 0). Returns as footsim_run (steps whose state stayed
 * finite and within bound), -1 for a mode without directional derivatives (0: tangent, 2: smooth).
 */
#include <math.h>
#include <string.h>

#include "footsim_lanes.h"
#include "steppers.h"

#define NZ (NX + FOOTSIM_STEP_DIR_TANGENT_NNZ_CARRY)
#define NP FOOTSIM_STEP_DIR_TANGENT_NNZ_P

typedef void (*dir_prepare_fn)(const double *p, const double *dp, const double *dt, double *d);
typedef void (*dir_lanes_fn)(const fs_vd *x, const fs_vd *carry, const fs_vd *dz, const fs_vd *stages,
                             const fs_vd *d, fs_vd *x_next, fs_vd *carry_next, fs_vd *dz_next, fs_vd *y, fs_vd *dy);

long footsim_run_sens(int mode, long n, const double *x0, const double *p, const double *stages, double dt,
                      double bound, long ndir, const double *DP, double *X, double *Y, double *dY) {
  const stepper *st = stepper_of(mode);
  dir_prepare_fn prepare;
  dir_lanes_fn step;
  double carry0[NC_MAX] = {0.0}, d[FOOTSIM_MODEL_ND_MAX];
  long done = n;
  int nd;
  if (mode == 0) {
    prepare = footsim_step_dir_tangent_prepare;
    step = FS_LANES_NAME(footsim_step_dir_tangent_fast);
    nd = FOOTSIM_STEP_DIR_TANGENT_ND;
  } else if (mode == 2) {
    prepare = footsim_step_dir_smooth_prepare;
    step = FS_LANES_NAME(footsim_step_dir_smooth_fast);
    nd = FOOTSIM_STEP_DIR_SMOOTH_ND;
  } else {
    return -1;
  }
  st->seed(x0, p, stages, &dt, carry0);
  for (long j0 = 0; j0 < (ndir > 0 ? ndir : 1); j0 += FS_LANES) {
    fs_vd D[FOOTSIM_MODEL_ND_MAX], Xv[2][NX], C[2][NC_MAX], Z[2][NZ], ST[NU], Yv[NY], dYv[NY];
    const long lanes = ndir - j0 < FS_LANES ? ndir - j0 : FS_LANES;
    long k;
    for (int l = 0; l < FS_LANES; ++l) {
      double zero[NP] = {0.0};
      prepare(p, l < lanes ? DP + (j0 + l) * NP : zero, &dt, d);
      for (int j = 0; j < nd; ++j) D[j][l] = d[j];
    }
    for (int j = 0; j < NX; ++j) Xv[0][j] = FS_V(x0[j]);
    for (int j = 0; j < FOOTSIM_STEP_DIR_TANGENT_NNZ_CARRY; ++j) C[0][j] = FS_V(carry0[j]);
    for (int j = 0; j < NZ; ++j) Z[0][j] = FS_V(0.0);
    memcpy(X, x0, NX * sizeof(double));
    for (k = 0; k < n; ++k) {
      const int a = k % 2, b = (k + 1) % 2;
      for (int j = 0; j < NU; ++j) ST[j] = FS_V(stages[k * NU + j]);
      step(Xv[a], C[a], Z[a], ST, D, Xv[b], C[b], Z[b], Yv, dYv);
      for (int j = 0; j < NX; ++j) X[(k + 1) * NX + j] = Xv[b][j][0];
      for (int j = 0; j < NY; ++j) Y[k * NY + j] = Yv[j][0];
      for (long l = 0; l < lanes; ++l)
        for (int j = 0; j < NY; ++j) dY[(k * ndir + j0 + l) * NY + j] = dYv[j][l];
      if (diverged(X + (k + 1) * NX, bound)) break;
    }
    done = k;
  }
  return done;
}
