/* The benchmark's reference: the tangent-mode RK4 step of footsim written by hand in plain C
 * (contact mode tangent: the Hertz stiffness blended over the contact patch at the arc junctions).
 *
 * The same state, scheme and outputs as the generated footsim_step_tangent_fast (derive/codegen.py):
 * Eq. 6 by clipped Newton steps (two at the first RK4 stage, one at the others) on the arc chosen by
 * the junction residuals,
 * warm-started from extrapolated guesses; sin and cos of the foot angle taken once per step and
 * turned along with Taylor polynomials; the expressions of the parameters alone computed once
 * (hand_prepare). It is NOT part of footsim: the model's one source is derive/; this file exists
 * so that runners/benchmark.py can time the generated step against what an expert writes by hand.
 * Parameters and outputs in the order of generated/manifest.json.
 */
#include <math.h>

#include "numerics.h" /* the generated step's sin and cos, so that the two steps differ only in how they are written */

#define HALF_PI 1.57079632679489661923
#define INLINE static inline __attribute__((always_inline)) /* one function body, as an expert writes it */

enum { M_P, M_MAX, M_MIN, G, E, NU, E_GROUND, NU_GROUND, K_T, K_THETA, ZETA, RESTITUTION, V_IMPACT,
       LAW, N_SPHERES, H_REF, ARC1 };
#define ARC(i, k) (ARC1 + 5 * (i) + (k)) /* k: 0 cx, 1 cy, 2 R, 3 phi_a, 4 phi_b */

typedef struct {
  double kt, ktheta, mp, g, mmax, mmin, zeta2, inv_mp, mpg, kt_mp, hrefv;
  double cx[3], cy[3], R[3], K[3], V[3];
  double b[2], inv_sum[2], c[2]; /* patch share u = (phi - b) / m * inv_sum + c */
  double theta_b[2], e_b[2], s_own[2]; /* at each junction: foot angle, lever arm, own share */
  double chi_v, visc_on, dt, dt2, dt6;
} hand_constants;

INLINE double smootherstep(double u) {
  double c = u < 0.0 ? 0.0 : (u > 1.0 ? 1.0 : u);
  return c * c * c * (10.0 + c * (-15.0 + 6.0 * c));
}

INLINE double smootherstep_slope(double u) {
  double c = u < 0.0 ? 0.0 : (u > 1.0 ? 1.0 : u);
  return 30.0 * c * c * (1.0 - c) * (1.0 - c);
}

void hand_prepare(const double *p, double dt, hand_constants *k) {
  double es = 1.0 / ((1.0 - p[NU] * p[NU]) / p[E] + (1.0 - p[NU_GROUND] * p[NU_GROUND]) / p[E_GROUND]);
  double e = p[RESTITUTION], law = p[LAW], chi;
  k->kt = p[K_T];
  k->ktheta = p[K_THETA];
  k->mp = p[M_P];
  k->g = p[G];
  k->mmax = p[M_MAX];
  k->mmin = p[M_MIN];
  k->zeta2 = 2.0 * p[ZETA];
  k->inv_mp = 1.0 / p[M_P];
  k->mpg = p[M_P] * p[G];
  k->kt_mp = p[K_T] * p[M_P];
  k->hrefv = p[H_REF];
  for (int i = 0; i < 3; ++i) {
    k->cx[i] = p[ARC(i, 0)];
    k->cy[i] = p[ARC(i, 1)];
    k->R[i] = p[ARC(i, 2)];
    k->K[i] = 4.0 / 3.0 * es * sqrt(k->R[i]);
    k->V[i] = 2.0 * p[ZETA] * sqrt(p[M_P] * 1.5 * k->K[i]);
  }
  chi = law < 0.5 ? 0.0 : law < 1.5 ? 1.5 * (1.0 - e) : law < 2.5 ? 0.75 * (1.0 - e * e) : 8.0 * (1.0 - e) / (5.0 * e);
  k->chi_v = chi / p[V_IMPACT];
  k->visc_on = law < 0.5;
  for (int j = 0; j < 2; ++j) {
    double h = 1.0 / sqrt(k->R[j]), t = 1.0 / sqrt(k->R[j + 1]), th, s, c;
    k->b[j] = p[ARC(j, 4)];
    k->inv_sum[j] = 1.0 / (h + t);
    k->c[j] = h * k->inv_sum[j];
    k->s_own[j] = smootherstep(k->c[j]);
    th = -HALF_PI - k->b[j];
    k->theta_b[j] = th;
    footsim_sincos(th, &s, &c);
    k->e_b[j] = (k->cx[j] - k->R[j] * s) * c - (k->cy[j] - k->R[j] * c) * s;
  }
  k->dt = dt;
  k->dt2 = dt / 2.0;
  k->dt6 = dt / 6.0;
}

/* The contact at one state: the penetration's powers and the damped force for a stiffness. */
typedef struct {
  double d, root, im, hertz, visc; /* hertz: d sqrt(d) (1 + chi_v u1); visc: (delta^1/4 - reg) u1 */
} penetration;

INLINE penetration penetrate(const hand_constants *k, double q1, double u1) {
  penetration c;
  c.d = q1 > 0.0 ? q1 : 0.0;
  c.root = sqrt(c.d + 1e-24);
  c.im = 1.0 / (c.root > 1e-3 ? c.root : 1e-3);
  c.hertz = c.d * c.root * (1.0 + k->chi_v * u1);
  c.visc = k->visc_on * (sqrt(c.root) - 1e-6) * u1;
  return c;
}

INLINE double damped(const penetration *c, double K, double V) { return K * c->hertz + V * c->visc; }

/* Eq. 6 on arc a at theta2 (sin, cos of the foot angle given): residual, its derivative, and
 * the force and geometry there. */
typedef struct {
  double r, dr, F, x, y, e;
} eq6;

INLINE eq6 residual(const hand_constants *k, const penetration *c, double theta1, double theta2, double S,
                    double C, int a, int slope) {
  eq6 o;
  double phi = -HALF_PI - (theta1 + theta2), K, V, dK = 0.0, dV = 0.0, Fd;
  double u0 = (phi - k->b[0]) * c->im * k->inv_sum[0] + k->c[0];
  double u1 = (phi - k->b[1]) * c->im * k->inv_sum[1] + k->c[1];
  double s0 = smootherstep(u0), s1 = smootherstep(u1);
  K = k->K[0] + s0 * (k->K[1] - k->K[0]) + s1 * (k->K[2] - k->K[1]);
  V = k->V[0] + s0 * (k->V[1] - k->V[0]) + s1 * (k->V[2] - k->V[1]);
  if (slope) { /* d/dtheta2: du/dtheta2 = -im inv_sum */
    double d0 = -smootherstep_slope(u0) * c->im * k->inv_sum[0];
    double d1 = -smootherstep_slope(u1) * c->im * k->inv_sum[1];
    dK = d0 * (k->K[1] - k->K[0]) + d1 * (k->K[2] - k->K[1]);
    dV = d0 * (k->V[1] - k->V[0]) + d1 * (k->V[2] - k->V[1]);
  }
  Fd = damped(c, K, V);
  o.F = Fd > 0.0 ? Fd : 0.0;
  o.x = k->cx[a] - k->R[a] * S;
  o.y = k->cy[a] - k->R[a] * C;
  o.e = o.x * C - o.y * S;
  o.r = k->ktheta * theta2 - o.F * o.e;
  if (slope) {
    double heav = Fd > 0.0;
    double dF = heav * (dK * c->hertz + dV * c->visc);
    double de = -k->R[a] - o.x * S - o.y * C;
    o.dr = k->ktheta - dF * o.e - o.F * de;
  }
  return o;
}

/* The arc of the root: junction j is passed when the residual at its foot angle, on arc j, is >= 0. */
INLINE int arc_of_root(const hand_constants *k, const penetration *c, double theta1) {
  int side[2];
  for (int j = 0; j < 2; ++j) {
    int o = 1 - j; /* the other junction's share at phi = b_j */
    double so = smootherstep((k->b[j] - k->b[o]) * c->im * k->inv_sum[o] + k->c[o]);
    double s0 = j == 0 ? k->s_own[0] : so, s1 = j == 1 ? k->s_own[1] : so, Fd, F;
    double K = k->K[0] + s0 * (k->K[1] - k->K[0]) + s1 * (k->K[2] - k->K[1]);
    double V = k->V[0] + s0 * (k->V[1] - k->V[0]) + s1 * (k->V[2] - k->V[1]);
    Fd = damped(c, K, V);
    F = Fd > 0.0 ? Fd : 0.0;
    side[j] = k->ktheta * (k->theta_b[j] - theta1) - F * k->e_b[j] < 0.0;
  }
  return side[0] ? 0 : (side[1] ? 1 : 2);
}

/* sin and cos of (angle + d) from S, C of the angle: Taylor polynomials of sin d, cos d to d^9, d^10
 * (|d| <= 0.05, a Newton step) or d^19, d^20 (|d| <= 1, from stage to stage). */
INLINE void rotate_short(double *S, double *C, double d) {
  double d2 = d * d;
  double s = d * (1.0 + d2 * (-1.0 / 6 + d2 * (1.0 / 120 + d2 * (-1.0 / 5040 + d2 * (1.0 / 362880)))));
  double c = 1.0 + d2 * (-0.5 + d2 * (1.0 / 24 + d2 * (-1.0 / 720 + d2 * (1.0 / 40320 + d2 * (-1.0 / 3628800)))));
  double S1 = *S * c + *C * s, C1 = *C * c - *S * s;
  *S = S1;
  *C = C1;
}

INLINE void rotate_long(double *S, double *C, double d) {
  double d2 = d * d;
  double s = -1.0 / 121645100408832000.0;
  double c = 1.0 / 2432902008176640000.0;
  s = 1.0 / 355687428096000.0 + d2 * s;
  s = -1.0 / 1307674368000.0 + d2 * s;
  s = 1.0 / 6227020800.0 + d2 * s;
  s = -1.0 / 39916800.0 + d2 * s;
  s = 1.0 / 362880.0 + d2 * s;
  s = -1.0 / 5040.0 + d2 * s;
  s = 1.0 / 120.0 + d2 * s;
  s = -1.0 / 6.0 + d2 * s;
  s = d * (1.0 + d2 * s);
  c = -1.0 / 6402373705728000.0 + d2 * c;
  c = 1.0 / 20922789888000.0 + d2 * c;
  c = -1.0 / 87178291200.0 + d2 * c;
  c = 1.0 / 479001600.0 + d2 * c;
  c = -1.0 / 3628800.0 + d2 * c;
  c = 1.0 / 40320.0 + d2 * c;
  c = -1.0 / 720.0 + d2 * c;
  c = 1.0 / 24.0 + d2 * c;
  c = -0.5 + d2 * c;
  c = 1.0 + d2 * c;
  {
    double S1 = *S * c + *C * s, C1 = *C * c - *S * s;
    *S = S1;
    *C = C1;
  }
}

typedef struct {
  double theta2, S, C;
  int arc;
  eq6 at; /* Eq. 6 at the solution */
} solved;

INLINE solved solve(const hand_constants *k, const penetration *c, double theta1, double guess, double S,
                    double C, int steps) {
  solved s;
  s.arc = arc_of_root(k, c, theta1);
  s.theta2 = guess;
  s.S = S;
  s.C = C;
  for (int i = 0; i < steps; ++i) {
    eq6 r = residual(k, c, theta1, s.theta2, s.S, s.C, s.arc, 1);
    double step = -r.r / r.dr;
    step = step > 0.05 ? 0.05 : (step < -0.05 ? -0.05 : step);
    s.theta2 += step;
    rotate_short(&s.S, &s.C, step);
  }
  { /* the equations of motion take the arc from the foot angle (the same where the root is on its arc) */
    double phi = -HALF_PI - (theta1 + s.theta2);
    s.arc = phi < k->b[0] ? 0 : (phi < k->b[1] ? 1 : 2);
  }
  s.at = residual(k, c, theta1, s.theta2, s.S, s.C, s.arc, 0);
  return s;
}

/* dx/dt at x with Eq. 6 solved; also M and Delta q2. */
INLINE void rhs(const hand_constants *k, const double *x, double w, const solved *s, double *xdot, double *M_out,
                double *dq2_out) {
  double H = -(s->at.x * s->S + s->at.y * s->C), dq2 = k->hrefv - H, q2 = x[0] + dq2;
  double Mw = k->mmax * w, M = Mw > k->mmin ? Mw : k->mmin;
  double ct = k->zeta2 * sqrt(k->kt_mp * M / (k->mp + M));
  double spring = k->kt * (x[1] - q2), damping = ct * (x[2] - x[3]);
  xdot[0] = x[2];
  xdot[1] = x[3];
  xdot[2] = (k->mpg + spring - s->at.F - damping) * k->inv_mp;
  xdot[3] = (M * k->g - spring + damping) / M;
  *M_out = M;
  *dq2_out = dq2;
}

INLINE double clip(double v, double b) { return v > b ? b : (v < -b ? -b : v); }

void hand_step(const double *x, const double *carry, const double *stages, const hand_constants *k,
               double *x_next, double *carry_next, double *y) {
  double k1[4], k2[4], k3[4], k4[4], xs[4], M, dq2, M_, dq2_, S, C, jump;
  double t1, slope, curve;
  penetration c;
  solved s1, s2, s3, s4;
  c = penetrate(k, x[0], x[2]);
  footsim_sincos(stages[1] + carry[0], &S, &C);
  s1 = solve(k, &c, stages[1], carry[0], S, C, 2);
  t1 = s1.theta2;
  rhs(k, x, stages[0], &s1, k1, &M, &dq2);
  slope = (3.0 * t1 - 4.0 * carry[1] + carry[2]) / 2.0;
  curve = (t1 - 2.0 * carry[1] + carry[2]) / 2.0;
  for (int i = 0; i < 4; ++i) xs[i] = x[i] + k->dt2 * k1[i];
  c = penetrate(k, xs[0], xs[2]);
  jump = clip(slope / 2.0 + curve / 4.0, 0.2);
  S = s1.S;
  C = s1.C;
  rotate_long(&S, &C, stages[3] - stages[1] + jump);
  s2 = solve(k, &c, stages[3], t1 + jump, S, C, 1);
  rhs(k, xs, stages[2], &s2, k2, &M_, &dq2_);
  for (int i = 0; i < 4; ++i) xs[i] = x[i] + k->dt2 * k2[i];
  c = penetrate(k, xs[0], xs[2]);
  s3 = solve(k, &c, stages[3], s2.theta2, s2.S, s2.C, 1);
  rhs(k, xs, stages[2], &s3, k3, &M_, &dq2_);
  for (int i = 0; i < 4; ++i) xs[i] = x[i] + k->dt * k3[i];
  c = penetrate(k, xs[0], xs[2]);
  jump = clip(slope + curve, 0.2);
  S = s1.S;
  C = s1.C;
  rotate_long(&S, &C, stages[5] - stages[1] + jump);
  s4 = solve(k, &c, stages[5], t1 + jump, S, C, 1);
  rhs(k, xs, stages[4], &s4, k4, &M_, &dq2_);
  for (int i = 0; i < 4; ++i) x_next[i] = x[i] + k->dt6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  carry_next[0] = s4.theta2;
  carry_next[1] = t1;
  carry_next[2] = carry[1];
  y[0] = x[0];
  y[1] = x[0] + dq2;
  y[2] = x[1];
  y[3] = x[2];
  y[4] = x[3];
  y[5] = stages[1];
  y[6] = t1;
  y[7] = s1.at.F;
  y[8] = s1.at.x;
  y[9] = s1.at.e;
  y[10] = s1.arc + 1;
  y[11] = M;
  y[12] = s1.at.r;
  y[13] = dq2;
}
