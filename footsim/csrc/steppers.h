/* The generated step functions of each driver mode, shared by run.c and batch.c.
 *
 * mode = contact mode + 4 x rolling, in the order of derive.sole.MODES and derive.dynamics.ROLLING:
 * 0: tangent point, 1: spheres, 2: smooth, 3: sharp (exact rolling); 4, 5, 7: tangent, spheres and
 * sharp with the incremental rolling of Eq. 12 (6, smooth incremental, is not generated).
 */
#ifndef FOOTSIM_STEPPERS_H
#define FOOTSIM_STEPPERS_H

#include <math.h>

#include "footsim_model.h"

typedef void (*prepare_fn)(const double *p, const double *dt, double *d);
typedef void (*step_fn)(const double *x, const double *carry, const double *stages, const double *d,
                        double *x_next, double *carry_next, double *y);
typedef void (*seed_fn)(const double *x, const double *p, const double *stages, const double *dt, double *carry);
typedef void (*geometry_fn)(const double *theta, const double *p, double *x_c, double *y_c, double *R,
                            double *active, double *e, double *ankle_height, double *delta_q2);

typedef struct {
  prepare_fn prepare;
  step_fn step;
  seed_fn seed;
  geometry_fn geometry;
  int nd, nc;
} stepper;

#define N_MODES 8
#define NX FOOTSIM_STEP_TANGENT_NNZ_X
#define NU FOOTSIM_STEP_TANGENT_NNZ_STAGES
#define NY FOOTSIM_STEP_TANGENT_NNZ_Y
#define NC_MAX 4

static const stepper STEPPERS[N_MODES] = {
    {footsim_step_tangent_prepare, footsim_step_tangent_fast, footsim_seed_tangent, footsim_geometry_tangent,
     FOOTSIM_STEP_TANGENT_ND, FOOTSIM_STEP_TANGENT_NNZ_CARRY},
    {footsim_step_spheres_prepare, footsim_step_spheres_fast, footsim_seed_spheres, footsim_geometry_spheres,
     FOOTSIM_STEP_SPHERES_ND, FOOTSIM_STEP_SPHERES_NNZ_CARRY},
    {footsim_step_smooth_prepare, footsim_step_smooth_fast, footsim_seed_smooth, footsim_geometry_smooth,
     FOOTSIM_STEP_SMOOTH_ND, FOOTSIM_STEP_SMOOTH_NNZ_CARRY},
    {footsim_step_sharp_prepare, footsim_step_sharp_fast, footsim_seed_sharp, footsim_geometry_sharp,
     FOOTSIM_STEP_SHARP_ND, FOOTSIM_STEP_SHARP_NNZ_CARRY},
    {footsim_step_incremental_tangent_prepare, footsim_step_incremental_tangent_fast, footsim_seed_tangent,
     footsim_geometry_tangent, FOOTSIM_STEP_INCREMENTAL_TANGENT_ND, FOOTSIM_STEP_INCREMENTAL_TANGENT_NNZ_CARRY},
    {footsim_step_incremental_spheres_prepare, footsim_step_incremental_spheres_fast, footsim_seed_spheres,
     footsim_geometry_spheres, FOOTSIM_STEP_INCREMENTAL_SPHERES_ND, FOOTSIM_STEP_INCREMENTAL_SPHERES_NNZ_CARRY},
    {0, 0, 0, 0, 0, 0},
    {footsim_step_incremental_sharp_prepare, footsim_step_incremental_sharp_fast, footsim_seed_sharp,
     footsim_geometry_sharp, FOOTSIM_STEP_INCREMENTAL_SHARP_ND, FOOTSIM_STEP_INCREMENTAL_SHARP_NNZ_CARRY}};

/* A state of NX values that left the bound (or is not finite): the run has diverged. */
static inline int diverged(const double *x, double bound) {
  for (int i = 0; i < NX; ++i)
    if (!isfinite(x[i]) || fabs(x[i]) > bound) return 1;
  return 0;
}

/* H_ref, the ankle height at the foot angle theta of heel strike: the geometry with p[h_ref] = 0;
 * p[h_ref] is left holding it. */
static inline double set_ankle_height(const stepper *st, double theta, double *p, int h_ref) {
  double xc, yc, R, active, e, height, dq2;
  p[h_ref] = 0.0;
  st->geometry(&theta, p, &xc, &yc, &R, &active, &e, &height, &dq2);
  return p[h_ref] = height;
}

static inline const stepper *stepper_of(int mode) {
  return (mode < 0 || mode >= N_MODES || !STEPPERS[mode].step) ? 0 : &STEPPERS[mode];
}

#endif /* FOOTSIM_STEPPERS_H */
