/* Many stances in one call, reduced in C to the summary numbers of each (footsim_batch).
 *
 * Only loops: the equations are the generated steps'. Sample i has the model's parameters
 * P[i] (H_ref is computed here: the ankle height at the first leg angle) and the settings
 * S[i] = (steps, dt, v0, table, theta_lo, theta_hi): the stance runs `steps` RK4 steps of dt from
 * x0 = (0, 0, v0, v0) under the inputs of table `table` of TB, rows (time [s], w, theta1 [rad])
 * of nt points each, interpolated at the stage times exactly as numpy.interp does (the same
 * operations in the same order: a stance equals footsim.model.simulation.simulate_stance bit for bit);
 * [theta_lo, theta_hi] is the foot-angle range on the sole [rad]. Per sample it writes NM numbers
 * (enum below): the extremes over the steps before the first bad one, the number of steps whose
 * state stayed finite and within bound, and the first step with a non-finite output or
 * |theta2| > theta2_bound.
 *
 * Modes tangent and sharp (exact rolling) run FS_LANES stances in lockstep on the generated
 * *_fast_lanes steps; the others one stance at a time. Work is shared by `threads` POSIX threads
 * (the caller's Python thread releases the GIL during the call). Returns 0, or -1 for a mode that
 * does not exist.
 */
#include <math.h>
#include <pthread.h>
#include <string.h>

#include "footsim_lanes.h"
#include "steppers.h"

enum { M_PEAK_FORCE, M_THETA2_MIN, M_THETA2_MAX, M_Q3_MAX, M_Q1_MAX, M_RESIDUAL_MAX, M_LEFT_SOLE, M_DONE,
       M_FIRST_BAD, NM };
enum { S_STEPS, S_DT, S_V0, S_TABLE, S_THETA_LO, S_THETA_HI, NS };
enum { C_FORCE, C_THETA1, C_THETA2, C_Q3, C_Q1, C_RESIDUAL, NCH };

typedef struct {
  int mode, h_ref;
  long n, np, nt;
  const double *P, *S, *TB;
  const int *ch;
  double bound, theta2_bound;
  double *M;
  long next;
  pthread_mutex_t lock;
} job;

/* One stance's inputs: its table and a cursor in it. */
typedef struct {
  const double *s, *t, *w, *th;
  long nt, j;
} inputs;

/* numpy.interp(x, t, f) for the stance's table t (increasing): f held beyond the ends, the
 * segment's slope times the distance from its start, NumPy's fallbacks for a non-finite result. */
static double interp(inputs *in, const double *f, double x) {
  const double *t = in->t;
  const long n = in->nt;
  long j = in->j;
  double slope, r;
  if (x != x) return x;
  if (n == 1 || x < t[0]) return f[0];
  if (x >= t[n - 1]) return f[n - 1];
  while (j > 0 && x < t[j]) --j;
  while (j + 1 < n && t[j + 1] <= x) ++j;
  in->j = j;
  if (t[j] == x) return f[j];
  slope = (f[j + 1] - f[j]) / (t[j + 1] - t[j]);
  r = slope * (x - t[j]) + f[j];
  if (r != r) {
    r = slope * (x - t[j + 1]) + f[j + 1];
    if (r != r && f[j] == f[j + 1]) r = f[j];
  }
  return r;
}

/* (w, theta1) at t, t + dt/2, t + dt of step k, t = k dt (footsim.model.prescribed.Inputs.stages). */
static void stages_at(inputs *in, long k, double *st) {
  const double dt = in->s[S_DT], t = (double)k * dt, times[3] = {t, t + dt / 2, t + dt};
  for (int h = 0; h < 3; ++h) {
    st[2 * h] = interp(in, in->w, times[h]); /* the same x: the cursor stays */
    st[2 * h + 1] = interp(in, in->th, times[h]);
  }
}

static long steps_of(const double *s) { return (long)s[S_STEPS]; }

/* The sample's p with H_ref, its first stages and the initial state. */
static void start(const job *jb, long i, const stepper *st, double *p, inputs *in, double *x0, double *st0) {
  memcpy(p, jb->P + i * jb->np, (size_t)jb->np * sizeof(double));
  in->s = jb->S + i * NS;
  in->nt = jb->nt;
  in->t = jb->TB + (long)in->s[S_TABLE] * 3 * jb->nt;
  in->w = in->t + jb->nt;
  in->th = in->w + jb->nt;
  in->j = 0;
  stages_at(in, 0, st0);
  in->j = 0;
  set_ankle_height(st, st0[1], p, jb->h_ref);
  x0[0] = x0[1] = 0.0;
  x0[2] = x0[3] = in->s[S_V0];
}

static void reset(double *m) {
  m[M_PEAK_FORCE] = m[M_THETA2_MAX] = m[M_Q3_MAX] = m[M_Q1_MAX] = -INFINITY;
  m[M_THETA2_MIN] = INFINITY;
  m[M_RESIDUAL_MAX] = m[M_LEFT_SOLE] = 0.0;
  m[M_DONE] = m[M_FIRST_BAD] = -1.0;
}

/* Step k's outputs y into the sample's numbers; 0 once the sample has gone wrong. */
static int reduce(const job *jb, const double *s, const double *y, long k, double *m) {
  const int *ch = jb->ch;
  double theta2 = y[ch[C_THETA2]], theta = y[ch[C_THETA1]] + theta2;
  for (int c = 0; c < NY; ++c)
    if (!isfinite(y[c])) {
      m[M_FIRST_BAD] = (double)k;
      return 0;
    }
  if (fabs(theta2) > jb->theta2_bound) {
    m[M_FIRST_BAD] = (double)k;
    return 0;
  }
  m[M_PEAK_FORCE] = fmax(m[M_PEAK_FORCE], y[ch[C_FORCE]]);
  m[M_THETA2_MIN] = fmin(m[M_THETA2_MIN], theta2);
  m[M_THETA2_MAX] = fmax(m[M_THETA2_MAX], theta2);
  m[M_Q3_MAX] = fmax(m[M_Q3_MAX], y[ch[C_Q3]]);
  m[M_Q1_MAX] = fmax(m[M_Q1_MAX], y[ch[C_Q1]]);
  m[M_RESIDUAL_MAX] = fmax(m[M_RESIDUAL_MAX], fabs(y[ch[C_RESIDUAL]]));
  if (theta < s[S_THETA_LO] || theta > s[S_THETA_HI]) m[M_LEFT_SOLE] = 1.0;
  return 1;
}

static void one(const job *jb, long i) {
  const stepper *st = stepper_of(jb->mode);
  double p[FOOTSIM_STEP_TANGENT_NNZ_P], d[FOOTSIM_MODEL_ND_MAX], x[2][NX], carry[2][NC_MAX] = {{0.0}};
  double stages[NU], y[NY], *m = jb->M + i * NM;
  inputs in;
  long n, k;
  int ok = 1;
  start(jb, i, st, p, &in, x[0], stages);
  n = steps_of(in.s);
  reset(m);
  st->seed(x[0], p, stages, &in.s[S_DT], carry[0]);
  st->prepare(p, &in.s[S_DT], d);
  for (k = 0; k < n; ++k) {
    if (k) stages_at(&in, k, stages);
    st->step(x[k % 2], carry[k % 2], stages, d, x[(k + 1) % 2], carry[(k + 1) % 2], y);
    if (ok) ok = reduce(jb, in.s, y, k, m);
    if (diverged(x[(k + 1) % 2], jb->bound)) break;
  }
  m[M_DONE] = (double)k;
}

typedef void (*lanes_fn)(const fs_vd *x, const fs_vd *carry, const fs_vd *stages, const fs_vd *d, fs_vd *x_next,
                         fs_vd *carry_next, fs_vd *y);

/* Lanes with the same table and dt share their stages. */
static int same_inputs(const inputs *in, int count) {
  for (int l = 1; l < count; ++l)
    if (in[l].t != in[0].t || in[l].s[S_DT] != in[0].s[S_DT]) return 0;
  return 1;
}

FS_INLINE fs_vl bad_value(fs_vd v) { return (fs_vl)(v != v) | (fs_vl)(fs_fabs(v) == INFINITY); }

/* FS_LANES samples from i0 (count of them real; the rest repeat the first) in lockstep; the
 * reductions of reduce() on vectors, a lane's numbers frozen from its first bad output on. */
static void lanes(const job *jb, long i0, int count, lanes_fn fast) {
  const stepper *st = stepper_of(jb->mode);
  const int *ch = jb->ch;
  double p[FOOTSIM_STEP_TANGENT_NNZ_P], d[FOOTSIM_MODEL_ND_MAX], x0[NX], c0[NC_MAX], st0[NU];
  fs_vd D[FOOTSIM_MODEL_ND_MAX], X[2][NX], C[2][NC_MAX], ST[NU], Y[NY], N, LO, HI;
  fs_vd peak = FS_V(-INFINITY), t2min = FS_V(INFINITY), t2max = FS_V(-INFINITY), q3 = FS_V(-INFINITY),
        q1 = FS_V(-INFINITY), res = FS_V(0.0), left = FS_V(0.0), done = FS_V(-1.0), first_bad = FS_V(-1.0);
  fs_vl ok = (fs_vl)(FS_V(0.0) == 0.0), live = ok; /* all set */
  inputs in[FS_LANES];
  long longest = 0;
  int shared;
  for (int l = 0; l < FS_LANES; ++l) {
    long i = i0 + (l < count ? l : 0);
    start(jb, i, st, p, &in[l], x0, st0);
    st->seed(x0, p, st0, &in[l].s[S_DT], c0);
    st->prepare(p, &in[l].s[S_DT], d);
    for (int j = 0; j < st->nd; ++j) D[j][l] = d[j];
    for (int j = 0; j < NX; ++j) X[0][j][l] = x0[j];
    for (int j = 0; j < st->nc; ++j) C[0][j][l] = c0[j];
    N[l] = (double)steps_of(in[l].s);
    LO[l] = in[l].s[S_THETA_LO];
    HI[l] = in[l].s[S_THETA_HI];
    if (N[l] > longest) longest = (long)N[l];
  }
  shared = same_inputs(in, FS_LANES);
  for (long k = 0; k < longest; ++k) {
    const int a = k % 2, b = (k + 1) % 2;
    const fs_vd kv = FS_V((double)k);
    fs_vl bad = (fs_vl)(kv != kv), ended, use;
    for (int l = 0; l < (shared ? 1 : FS_LANES); ++l) {
      double s[NU];
      stages_at(&in[l], k, s);
      for (int j = 0; j < NU; ++j) ST[j][l] = s[j];
    }
    if (shared)
      for (int j = 0; j < NU; ++j) ST[j] = FS_V(ST[j][0]);
    fast(X[a], C[a], ST, D, X[b], C[b], Y);
    ended = live & (fs_vl)(kv >= N); /* the stance has run its steps */
    done = fs_sel(ended, kv, done);
    live &= ~ended;
    for (int j = 0; j < NY; ++j) bad |= bad_value(Y[j]);
    bad |= (fs_vl)(fs_fabs(Y[ch[C_THETA2]]) > jb->theta2_bound);
    first_bad = fs_sel(live & ok & bad, kv, first_bad);
    ok &= ~bad;
    use = live & ok;
    peak = fs_sel(use, fs_sel((fs_vl)(Y[ch[C_FORCE]] > peak), Y[ch[C_FORCE]], peak), peak);
    t2min = fs_sel(use, fs_sel((fs_vl)(Y[ch[C_THETA2]] < t2min), Y[ch[C_THETA2]], t2min), t2min);
    t2max = fs_sel(use, fs_sel((fs_vl)(Y[ch[C_THETA2]] > t2max), Y[ch[C_THETA2]], t2max), t2max);
    q3 = fs_sel(use, fs_sel((fs_vl)(Y[ch[C_Q3]] > q3), Y[ch[C_Q3]], q3), q3);
    q1 = fs_sel(use, fs_sel((fs_vl)(Y[ch[C_Q1]] > q1), Y[ch[C_Q1]], q1), q1);
    {
      fs_vd r = fs_fabs(Y[ch[C_RESIDUAL]]), theta = Y[ch[C_THETA1]] + Y[ch[C_THETA2]];
      res = fs_sel(use, fs_sel((fs_vl)(r > res), r, res), res);
      left = fs_sel(use & ((fs_vl)(theta < LO) | (fs_vl)(theta > HI)), FS_V(1.0), left);
    }
    {
      fs_vl out = (fs_vl)(kv != kv);
      for (int j = 0; j < NX; ++j) out |= bad_value(X[b][j]) | (fs_vl)(fs_fabs(X[b][j]) > jb->bound);
      out &= live;
      done = fs_sel(out, kv, done);
      live &= ~out;
    }
    {
      int alive = 0;
      for (int l = 0; l < count; ++l) alive |= live[l] != 0;
      if (!alive) break;
    }
  }
  done = fs_sel(live, N, done);
  for (int l = 0; l < count; ++l) {
    double *m = jb->M + (i0 + l) * NM;
    m[M_PEAK_FORCE] = peak[l];
    m[M_THETA2_MIN] = t2min[l];
    m[M_THETA2_MAX] = t2max[l];
    m[M_Q3_MAX] = q3[l];
    m[M_Q1_MAX] = q1[l];
    m[M_RESIDUAL_MAX] = res[l];
    m[M_LEFT_SOLE] = left[l];
    m[M_DONE] = done[l];
    m[M_FIRST_BAD] = first_bad[l];
  }
}

static lanes_fn lanes_of(int mode) {
  return mode == 0 ? FS_LANES_NAME(footsim_step_tangent_fast) : (mode == 3 ? FS_LANES_NAME(footsim_step_sharp_fast) : 0);
}

static void *work(void *arg) {
  job *jb = arg;
  const lanes_fn fast = lanes_of(jb->mode);
  const long group = fast ? FS_LANES : 1;
  for (;;) {
    long i0;
    pthread_mutex_lock(&jb->lock);
    i0 = jb->next;
    jb->next += group;
    pthread_mutex_unlock(&jb->lock);
    if (i0 >= jb->n) return 0;
    if (fast)
      lanes(jb, i0, (int)(jb->n - i0 < group ? jb->n - i0 : group), fast);
    else
      one(jb, i0);
  }
}

int footsim_batch_lanes(void) { return FS_LANES; }

int footsim_batch(int mode, long n, long np, const double *P, const double *S, long ntab, long nt,
                  const double *TB, int h_ref, const int *channels, double bound, double theta2_bound,
                  int threads, double *M) {
  job jb = {mode, h_ref, n, np, nt, P, S, TB, channels, bound, theta2_bound, M, 0,
            PTHREAD_MUTEX_INITIALIZER};
  pthread_t pool[64];
  int started = 0;
  if (!stepper_of(mode) || np != FOOTSIM_STEP_TANGENT_NNZ_P || nt < 1 || ntab < 1) return -1;
  for (long i = 0; i < n; ++i)
    if (S[i * NS + S_TABLE] < 0 || S[i * NS + S_TABLE] >= (double)ntab) return -1;
  if (threads < 1) threads = 1;
  if (threads > 64) threads = 64;
  for (int t = 1; t < threads; ++t)
    if (pthread_create(&pool[started], 0, work, &jb) == 0) ++started;
  work(&jb);
  for (int t = 0; t < started; ++t) pthread_join(pool[t], 0);
  return 0;
}
