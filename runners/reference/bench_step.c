/* Times the generated RK4 step of one contact mode against the hand-written one (handwritten_step.c)
 * on the same stance, interleaved, best of N runs; checks that their outputs agree.
 *
 *   bench_step INPUT N MODE [ONLY]   INPUT: binary doubles n, p[np], x0[4], dt, carry0[3], stages[6 n]
 *                                    MODE: tangent or sharp; ONLY: generated or handwritten, run alone
 *                                    once (for callgrind: the step functions are footsim_step_MODE_fast
 *                                    and hand_step_MODE)
 * prints: generated_ns hand_ns max_abs_output_difference max_abs_output
 */
#define _POSIX_C_SOURCE 199309L /* clock_gettime */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "footsim_model.h"

typedef struct {
  double pad[128];
} hand_constants_storage;
typedef void step_fn(const double *x, const double *carry, const double *stages, const void *k, double *x_next,
                     double *carry_next, double *y);
void hand_prepare(const double *p, double dt, void *k);
step_fn hand_step_tangent, hand_step_sharp;

#define NX 4
#define NC 3
#define NU 6
#define NY FOOTSIM_STEP_TANGENT_NNZ_Y
#define ND (FOOTSIM_STEP_TANGENT_ND > FOOTSIM_STEP_SHARP_ND ? FOOTSIM_STEP_TANGENT_ND : FOOTSIM_STEP_SHARP_ND)

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int main(int argc, char **argv) {
  FILE *f;
  double head, dt, x0[NX], carry0[NC], p[FOOTSIM_STEP_TANGENT_NNZ_P], d[ND];
  double *stages, *X, *Y, *Xh, *Yh, best_g = 1e30, best_h = 1e30, diff = 0.0, scale = 0.0;
  hand_constants_storage k;
  long n, reps;
  int sharp, run_g = 1, run_h = 1;
  step_fn *hand;
  if (argc < 4 || argc > 5 || !(f = fopen(argv[1], "rb"))) return 2;
  reps = atol(argv[2]);
  sharp = strcmp(argv[3], "sharp") == 0;
  if (!sharp && strcmp(argv[3], "tangent") != 0) return 2;
  if (argc == 5) {
    run_g = strcmp(argv[4], "generated") == 0;
    run_h = strcmp(argv[4], "handwritten") == 0;
    reps = 1;
  }
  hand = sharp ? hand_step_sharp : hand_step_tangent;
  if (fread(&head, sizeof head, 1, f) != 1) return 2;
  n = (long)head;
  stages = malloc(sizeof(double) * NU * (size_t)n);
  X = malloc(sizeof(double) * NX * (size_t)(n + 1));
  Xh = malloc(sizeof(double) * NX * (size_t)(n + 1));
  Y = calloc((size_t)NY * (size_t)n, sizeof(double));
  Yh = calloc((size_t)NY * (size_t)n, sizeof(double));
  if (fread(p, sizeof(double), FOOTSIM_STEP_TANGENT_NNZ_P, f) != FOOTSIM_STEP_TANGENT_NNZ_P ||
      fread(x0, sizeof(double), NX, f) != NX || fread(&dt, sizeof dt, 1, f) != 1 ||
      fread(carry0, sizeof(double), NC, f) != NC || fread(stages, sizeof(double), NU * (size_t)n, f) != NU * (size_t)n)
    return 2;
  fclose(f);
  for (long r = 0; r < reps; ++r) {
    double c[2][NC], t0;
    if (run_g) {
      memcpy(c[0], carry0, sizeof carry0);
      memcpy(X, x0, sizeof x0);
      t0 = now();
      if (sharp) {
        footsim_step_sharp_prepare(p, &dt, d);
        for (long i = 0; i < n; ++i)
          footsim_step_sharp_fast(X + NX * i, c[i % 2], stages + NU * i, d, X + NX * (i + 1), c[(i + 1) % 2], Y + NY * i);
      } else {
        footsim_step_tangent_prepare(p, &dt, d);
        for (long i = 0; i < n; ++i)
          footsim_step_tangent_fast(X + NX * i, c[i % 2], stages + NU * i, d, X + NX * (i + 1), c[(i + 1) % 2], Y + NY * i);
      }
      t0 = now() - t0;
      if (t0 < best_g) best_g = t0;
    }
    if (run_h) {
      memcpy(c[0], carry0, sizeof carry0);
      memcpy(Xh, x0, sizeof x0);
      t0 = now();
      hand_prepare(p, dt, &k);
      for (long i = 0; i < n; ++i) hand(Xh + NX * i, c[i % 2], stages + NU * i, &k, Xh + NX * (i + 1), c[(i + 1) % 2], Yh + NY * i);
      t0 = now() - t0;
      if (t0 < best_h) best_h = t0;
    }
  }
  for (long i = 0; i < NY * n; ++i) {
    double e = Y[i] > Yh[i] ? Y[i] - Yh[i] : Yh[i] - Y[i];
    if (e > diff) diff = e;
  }
  for (long i = 0; i < n; ++i) {
    double v = Y[NY * i + 7] > Yh[NY * i + 7] ? Y[NY * i + 7] : Yh[NY * i + 7];
    if (v > scale) scale = v;
  }
  printf("%.3f %.3f %.6g %.6g\n", 1e9 * best_g / (double)n, 1e9 * best_h / (double)n, diff, scale);
  return 0;
}
