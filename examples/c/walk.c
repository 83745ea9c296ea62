/* Runs a stance from C with the compiled footsim library and prints its peak contact force.
 *
 *   .venv/bin/python examples/c/write_stance.py build/walk_stance.txt       # the walk's p, x0 and stage inputs
 *   LIB=$(.venv/bin/python -c "from footsim.model import artifacts; print(artifacts.compile_library())")
 *   gcc -O2 -std=c99 -Igenerated examples/c/walk.c "$LIB" -Wl,-rpath,"$(dirname "$LIB")" -lm -o build/walk
 *   build/walk build/walk_stance.txt
 *
 * The library (build/libfootsim-<hash>.so) holds the generated model and footsim_run, the driver
 * of footsim/csrc/run.c that chains the generated RK4 step over the stance in one call. The stance
 * file (written by write_stance.py, format in its docstring) gives the driver's mode, the number
 * of steps, dt, the state bound, x0, the parameter vector p (order: generated/manifest.json) and
 * the inputs (w, theta1) at every step's three RK4 stages. Bad input: a message, exit status 2.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "footsim_model.h"

#define NX FOOTSIM_STEP_TANGENT_NNZ_X      /* state: q1, q3, u1, u3 */
#define NP FOOTSIM_STEP_TANGENT_NNZ_P      /* parameters */
#define NU FOOTSIM_STEP_TANGENT_NNZ_STAGES /* stage inputs of one step */
#define NY FOOTSIM_STEP_TANGENT_NNZ_Y      /* outputs of one step */

/* footsim/csrc/run.c: returns n when every state stayed finite and within bound. */
long footsim_run(int mode, long n, const double *x0, const double *p, const double *stages, double dt,
                 double bound, double *X, double *Y);

static const char *path = "";

static void fail(const char *what) {
  fprintf(stderr, "error: %s: %s\n", path, what);
  exit(2);
}

/* The next word must be `key`. */
static void expect(FILE *f, const char *key) {
  char word[32];
  if (fscanf(f, "%31s", word) != 1 || strcmp(word, key) != 0) fail(key);
}

static long read_long(FILE *f, const char *key) {
  long v;
  expect(f, key);
  if (fscanf(f, "%ld", &v) != 1) fail(key);
  return v;
}

static double read_double(FILE *f, const char *key) {
  double v;
  expect(f, key);
  if (fscanf(f, "%lf", &v) != 1) fail(key);
  return v;
}

static void read_doubles(FILE *f, const char *key, long count, double *out) {
  for (long i = 0; i < count; ++i)
    if (fscanf(f, "%lf", &out[i]) != 1) fail(key);
}

int main(int argc, char **argv) {
  if (argc != 2) {
    fprintf(stderr, "usage: %s STANCE_FILE (written by examples/c/write_stance.py)\n", argv[0]);
    return 2;
  }
  path = argv[1];
  FILE *f = fopen(path, "r");
  if (!f) fail("cannot open the file");
  if (read_long(f, "footsim-stance") != 1) fail("not a footsim stance file of version 1");
  int mode = (int)read_long(f, "mode");
  long n = read_long(f, "steps");
  double dt = read_double(f, "dt"), bound = read_double(f, "bound");
  long force = read_long(f, "force_column");
  double x0[NX], p[NP];
  if (read_long(f, "x0") != NX) fail("x0 has the wrong size for this footsim_model.h");
  read_doubles(f, "x0", NX, x0);
  if (read_long(f, "p") != NP) fail("p has the wrong size for this footsim_model.h");
  read_doubles(f, "p", NP, p);
  long width;
  if (read_long(f, "stages") != n || fscanf(f, "%ld", &width) != 1 || width != NU)
    fail("stages: expected one row of NU stage inputs per step");
  if (n < 1 || force < 0 || force >= NY) fail("steps or force_column out of range");
  double *stages = malloc(sizeof(double) * NU * n), *X = malloc(sizeof(double) * NX * (n + 1)),
         *Y = malloc(sizeof(double) * NY * n);
  if (!stages || !X || !Y) fail("out of memory");
  read_doubles(f, "stages", NU * n, stages);
  fclose(f);

  long done = footsim_run(mode, n, x0, p, stages, dt, bound, X, Y);
  if (done != n) {
    fprintf(stderr, "error: %s: the stance diverged at step %ld (or mode %d does not exist)\n", path, done + 1, mode);
    return 1;
  }
  long at = 0;
  for (long k = 1; k < n; ++k)
    if (Y[k * NY + force] > Y[at * NY + force]) at = k;
  printf("peak contact force %.17g N at t = %.6g s (%ld RK4 steps of %g s)\n", Y[at * NY + force], at * dt, n, dt);
  free(stages);
  free(X);
  free(Y);
  return 0;
}
