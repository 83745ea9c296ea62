/* Chains the generated RK4 step over a whole stance in one call (footsim_run; footsim_run_sens,
 * with directional derivatives, is in sens.c).
 *
 * Only a loop: every equation is in the generated footsim_step_* functions. The number of
 * steps is a run-time argument. Arrays are column-major, one column per step:
 *   stages: 6 x n (w, theta1 at t, t + dt/2, t + dt), X: 4 x (n + 1), Y: ny x n.
 * The expressions of the parameters and dt alone are computed once (footsim_step_*_prepare);
 * the carry (theta2 values that warm-start Eq. 6, and Delta q2 for the incremental rolling)
 * starts from footsim_seed_*. Returns n when every state stayed finite and within
 * |x_i| <= bound, else the index k of the step whose result left that range (X holds the
 * columns up to k + 1); -1 for a mode that does not exist (modes: steppers.h).
 */
#include <math.h>
#include <string.h>

#include "steppers.h"

long footsim_run(int mode, long n, const double *x0, const double *p, const double *stages, double dt,
                 double bound, double *X, double *Y) {
  double carry[2][NC_MAX] = {{0.0}}, d[FOOTSIM_MODEL_ND_MAX];
  const stepper *st = stepper_of(mode);
  long k;
  if (!st) return -1;
  st->seed(x0, p, stages, &dt, carry[0]); /* Delta q2 (incremental) stays zero */
  st->prepare(p, &dt, d);
  memcpy(X, x0, NX * sizeof(double));
  for (k = 0; k < n; ++k) {
    st->step(X + k * NX, carry[k % 2], stages + k * NU, d, X + (k + 1) * NX, carry[(k + 1) % 2], Y + k * NY);
    if (diverged(X + (k + 1) * NX, bound)) break;
  }
  return k;
}
