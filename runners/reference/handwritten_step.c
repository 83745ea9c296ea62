/* The benchmark's reference: footsim's RK4 step written by hand in plain C, for the contact modes
 * tangent (the Hertz stiffness blended over the contact patch at the arc junctions) and sharp (the
 * stiffness switched with the arc).
 *
 * The same state, scheme and outputs as the generated footsim_step_MODE_fast (derive/codegen.py):
 * Eq. 6 by clipped Newton steps (two at the first RK4 stage, one at the others) on the arc chosen by
 * the junction residuals, warm-started from extrapolated guesses; sin and cos of the foot angle
 * taken once per step and turned along with Taylor polynomials; the expressions of the parameters
 * alone computed once (hand_prepare). Written as an expert writes it (the techniques of issue 16):
 * - the arc chosen once per geometry point, its constants read through a pointer (the arc changes
 *   twice per stance: the branches predict well);
 * - the damped force of each arc (and, blended, of each stiffness step) once per stage, as
 *   K H + V P of the stage's penetration terms H and P: Newton's steps, the junction residuals and
 *   the equations of motion share them (sharp: the force of an arc is one of three values);
 * - the tangent point's lever arm e = cx cos - cy sin and h = cx sin + cy cos (the height R - h),
 *   with R (sin^2 + cos^2) = R;
 * - one division per effective mass, taken once for the two middle stages (the same w);
 * - the constants in one struct, the per-stage values in registers.
 * It is NOT part of footsim: the model's one source is derive/; this file exists so that
 * runners/benchmark_step.py can time the generated step against what an expert writes by hand.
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
  double cx, cy, R;
} arc;

typedef struct {
  arc arcs[3];
  double K[3], V[3];   /* per arc: Hertz stiffness, viscous coefficient (zero unless the viscous law) */
  double dK[2], dV[2]; /* per junction: the steps K[j + 1] - K[j], V[j + 1] - V[j] */
  double chi_v;        /* hysteresis factor / v_impact (zero for the viscous law) */
  double kt, ktheta, mp, g, mmax, mmin, zeta2, inv_mp, mpg, kt_mp, href;
  double b[2], theta_b[2], e_b[2];   /* per junction: normal angle, foot angle, lever arm on the arc before */
  double rate[2], c[2], s_own[2];    /* patch share u = (phi - b) / extent * rate + c, the own share at phi = b */
  double dt, dt2, dt6;
} hand_constants;

INLINE double smootherstep(double u) {
  double c = u < 0.0 ? 0.0 : (u > 1.0 ? 1.0 : u);
  return c * c * c * (10.0 + c * (-15.0 + 6.0 * c));
}

/* smootherstep(u), and its slope 30 c^2 (1 - c)^2 in *slope, of the one clamped c. */
INLINE double share(double u, double *slope) {
  double c = u < 0.0 ? 0.0 : (u > 1.0 ? 1.0 : u), c2 = c * c, o = 1.0 - c;
  *slope = 30.0 * c2 * o * o;
  return c2 * c * (10.0 + c * (-15.0 + 6.0 * c));
}

void hand_prepare(const double *p, double dt, hand_constants *k) {
  double es = 1.0 / ((1.0 - p[NU] * p[NU]) / p[E] + (1.0 - p[NU_GROUND] * p[NU_GROUND]) / p[E_GROUND]);
  double e = p[RESTITUTION], law = p[LAW], chi;
  int viscous = law < 0.5;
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
  k->href = p[H_REF];
  for (int i = 0; i < 3; ++i) {
    k->arcs[i].cx = p[ARC(i, 0)];
    k->arcs[i].cy = p[ARC(i, 1)];
    k->arcs[i].R = p[ARC(i, 2)];
    k->K[i] = 4.0 / 3.0 * es * sqrt(k->arcs[i].R);
    k->V[i] = viscous ? 2.0 * p[ZETA] * sqrt(p[M_P] * 1.5 * k->K[i]) : 0.0;
  }
  chi = viscous ? 0.0 : law < 1.5 ? 1.5 * (1.0 - e) : law < 2.5 ? 0.75 * (1.0 - e * e) : 8.0 * (1.0 - e) / (5.0 * e);
  k->chi_v = chi / p[V_IMPACT];
  for (int j = 0; j < 2; ++j) {
    double h = 1.0 / sqrt(k->arcs[j].R), t = 1.0 / sqrt(k->arcs[j + 1].R), s, c;
    k->dK[j] = k->K[j + 1] - k->K[j];
    k->dV[j] = k->V[j + 1] - k->V[j];
    k->b[j] = p[ARC(j, 4)];
    k->rate[j] = 1.0 / (h + t);
    k->c[j] = h * k->rate[j];
    k->s_own[j] = smootherstep(k->c[j]);
    k->theta_b[j] = -HALF_PI - k->b[j];
    footsim_sincos(k->theta_b[j], &s, &c);
    k->e_b[j] = k->arcs[j].cx * c - k->arcs[j].cy * s;
  }
  k->dt = dt;
  k->dt2 = dt / 2.0;
  k->dt6 = dt / 6.0;
}

/* One stage's penetration: the damped force of each arc, A[i] = K[i] H + V[i] P, and of each
 * stiffness step (dA), with H = d sqrt(d) (1 + chi_v u1), P = (delta^(1/4) - reg) u1. */
typedef struct {
  double A[3], dA[2], im; /* im: 1 / the patch extent */
} penetration;

INLINE penetration penetrate(const hand_constants *k, double q1, double u1, int sharp) {
  penetration c;
  double d = q1 > 0.0 ? q1 : 0.0, root = footsim_sqrt(d + 1e-24);
  double H = d * root * (1.0 + k->chi_v * u1), P = (footsim_sqrt(root) - 1e-6) * u1;
  for (int i = 0; i < 3; ++i) c.A[i] = k->K[i] * H + k->V[i] * P;
  if (!sharp) {
    for (int j = 0; j < 2; ++j) c.dA[j] = k->dK[j] * H + k->dV[j] * P;
    c.im = 1.0 / (root > 1e-3 ? root : 1e-3);
  }
  return c;
}

INLINE double positive(double F) { return F > 0.0 ? F : 0.0; }

/* The blended damped force at the foot angle theta (normal angle phi - b_j = theta_b_j - theta),
 * and (slope) its derivative in theta2. */
INLINE double blended(const hand_constants *k, const penetration *c, double theta, double *slope) {
  double w0 = c->im * k->rate[0], w1 = c->im * k->rate[1], d0, d1;
  double s0 = share((k->theta_b[0] - theta) * w0 + k->c[0], &d0);
  double s1 = share((k->theta_b[1] - theta) * w1 + k->c[1], &d1);
  *slope = -(d0 * w0 * c->dA[0] + d1 * w1 * c->dA[1]);
  return c->A[0] + s0 * c->dA[0] + s1 * c->dA[1];
}

INLINE double blended_force(const hand_constants *k, const penetration *c, double theta) {
  double w0 = c->im * k->rate[0], w1 = c->im * k->rate[1];
  double s0 = smootherstep((k->theta_b[0] - theta) * w0 + k->c[0]);
  double s1 = smootherstep((k->theta_b[1] - theta) * w1 + k->c[1]);
  return c->A[0] + s0 * c->dA[0] + s1 * c->dA[1];
}

/* The arc of the root: junction j is passed when the residual at its foot angle, on arc j, is >= 0. */
INLINE int arc_of_root(const hand_constants *k, const penetration *c, double theta1, int sharp) {
  double F0, F1;
  if (sharp) {
    F0 = positive(c->A[0]);
    F1 = positive(c->A[1]);
  } else { /* at phi = b_j the own share is a constant, the other's depends on the extent */
    double s1 = smootherstep((k->b[0] - k->b[1]) * c->im * k->rate[1] + k->c[1]);
    double s0 = smootherstep((k->b[1] - k->b[0]) * c->im * k->rate[0] + k->c[0]);
    F0 = positive(c->A[0] + k->s_own[0] * c->dA[0] + s1 * c->dA[1]);
    F1 = positive(c->A[0] + s0 * c->dA[0] + k->s_own[1] * c->dA[1]);
  }
  if (k->ktheta * (k->theta_b[0] - theta1) - F0 * k->e_b[0] < 0.0) return 0;
  return k->ktheta * (k->theta_b[1] - theta1) - F1 * k->e_b[1] < 0.0 ? 1 : 2;
}

/* sin and cos of (angle + d) from S, C of the angle: Taylor polynomials of sin d, cos d to d^7, d^8
 * (|d| <= 0.05, a Newton step) or d^17, d^18 (|d| <= 1, from stage to stage). */
INLINE void rotate_short(double *S, double *C, double d) {
  double d2 = d * d;
  double s = d * (1.0 + d2 * (-1.0 / 6 + d2 * (1.0 / 120 + d2 * (-1.0 / 5040))));
  double c = 1.0 + d2 * (-0.5 + d2 * (1.0 / 24 + d2 * (-1.0 / 720 + d2 * (1.0 / 40320))));
  double S1 = *S * c + *C * s, C1 = *C * c - *S * s;
  *S = S1;
  *C = C1;
}

INLINE void rotate_long(double *S, double *C, double d) {
  double d2 = d * d, s = 1.0 / 355687428096000.0, c = -1.0 / 6402373705728000.0;
  s = -1.0 / 1307674368000.0 + d2 * s;
  s = 1.0 / 6227020800.0 + d2 * s;
  s = -1.0 / 39916800.0 + d2 * s;
  s = 1.0 / 362880.0 + d2 * s;
  s = -1.0 / 5040.0 + d2 * s;
  s = 1.0 / 120.0 + d2 * s;
  s = -1.0 / 6.0 + d2 * s;
  s = d * (1.0 + d2 * s);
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

/* Eq. 6 solved at one stage, and the model there (its arc from the foot angle). */
typedef struct {
  double theta2, S, C, F, e, x, height, r;
  int arc;
} solved;

INLINE solved solve(const hand_constants *k, const penetration *c, double theta1, double guess, double S,
                    double C, int steps, int sharp) {
  solved s;
  const arc *a = k->arcs + arc_of_root(k, c, theta1, sharp);
  double F = 0.0, Fd, dFd = 0.0;
  s.theta2 = guess;
  if (sharp) F = positive(c->A[a - k->arcs]);
  for (int i = 0; i < steps; ++i) {
    double e = a->cx * C - a->cy * S, h = a->cx * S + a->cy * C, r, dr, step;
    if (!sharp) {
      Fd = blended(k, c, theta1 + s.theta2, &dFd);
      F = positive(Fd);
      dFd = Fd > 0.0 ? dFd : 0.0;
    }
    r = k->ktheta * s.theta2 - F * e;
    dr = k->ktheta - dFd * e + F * h;
    step = -r / dr;
    step = step > 0.05 ? 0.05 : (step < -0.05 ? -0.05 : step);
    s.theta2 += step;
    rotate_short(&S, &C, step);
  }
  { /* the equations of motion take the arc from the foot angle (the same where the root is on its arc) */
    double theta = theta1 + s.theta2, phi = -HALF_PI - theta;
    s.arc = phi < k->b[0] ? 0 : (phi < k->b[1] ? 1 : 2);
    a = k->arcs + s.arc;
    s.F = positive(sharp ? c->A[s.arc] : blended_force(k, c, theta));
  }
  s.S = S;
  s.C = C;
  s.e = a->cx * C - a->cy * S;
  s.x = a->cx - a->R * S;
  s.height = a->R - (a->cx * S + a->cy * C);
  s.r = k->ktheta * s.theta2 - s.F * s.e;
  return s;
}

/* The effective mass of one stage's w and what the equations of motion need of it, with one division. */
typedef struct {
  double M, inv_M, ct;
} mass;

INLINE mass effective(const hand_constants *k, double w) {
  mass m;
  double Mw = k->mmax * w, sum, inv;
  m.M = Mw > k->mmin ? Mw : k->mmin;
  sum = k->mp + m.M;
  inv = 1.0 / (m.M * sum);
  m.inv_M = sum * inv;
  m.ct = k->zeta2 * footsim_sqrt(k->kt_mp * m.M * m.M * inv);
  return m;
}

/* dx/dt at x with Eq. 6 solved; Delta q2. */
INLINE double rhs(const hand_constants *k, const double *x, const mass *m, const solved *s, double *xdot) {
  double dq2 = k->href - s->height, q2 = x[0] + dq2;
  double spring = k->kt * (x[1] - q2), damping = m->ct * (x[2] - x[3]);
  xdot[0] = x[2];
  xdot[1] = x[3];
  xdot[2] = (k->mpg + spring - s->F - damping) * k->inv_mp;
  xdot[3] = (m->M * k->g - spring + damping) * m->inv_M;
  return dq2;
}

INLINE double clip(double v, double b) { return v > b ? b : (v < -b ? -b : v); }

INLINE void step(const double *x, const double *carry, const double *stages, const hand_constants *k,
                 double *x_next, double *carry_next, double *y, int sharp) {
  double k1[4], k2[4], k3[4], k4[4], xs[4], dq2, S, C, jump, t1, slope, curve;
  mass m0 = effective(k, stages[0]), mh = effective(k, stages[2]), m1 = effective(k, stages[4]);
  penetration c;
  solved s1, s2, s3, s4;
  c = penetrate(k, x[0], x[2], sharp);
  footsim_sincos(stages[1] + carry[0], &S, &C);
  s1 = solve(k, &c, stages[1], carry[0], S, C, 2, sharp);
  t1 = s1.theta2;
  dq2 = rhs(k, x, &m0, &s1, k1);
  slope = (3.0 * t1 - 4.0 * carry[1] + carry[2]) / 2.0;
  curve = (t1 - 2.0 * carry[1] + carry[2]) / 2.0;
  for (int i = 0; i < 4; ++i) xs[i] = x[i] + k->dt2 * k1[i];
  c = penetrate(k, xs[0], xs[2], sharp);
  jump = clip(slope / 2.0 + curve / 4.0, 0.2);
  S = s1.S;
  C = s1.C;
  rotate_long(&S, &C, stages[3] - stages[1] + jump);
  s2 = solve(k, &c, stages[3], t1 + jump, S, C, 1, sharp);
  rhs(k, xs, &mh, &s2, k2);
  for (int i = 0; i < 4; ++i) xs[i] = x[i] + k->dt2 * k2[i];
  c = penetrate(k, xs[0], xs[2], sharp);
  s3 = solve(k, &c, stages[3], s2.theta2, s2.S, s2.C, 1, sharp);
  rhs(k, xs, &mh, &s3, k3);
  for (int i = 0; i < 4; ++i) xs[i] = x[i] + k->dt * k3[i];
  c = penetrate(k, xs[0], xs[2], sharp);
  jump = clip(slope + curve, 0.2);
  S = s1.S;
  C = s1.C;
  rotate_long(&S, &C, stages[5] - stages[1] + jump);
  s4 = solve(k, &c, stages[5], t1 + jump, S, C, 1, sharp);
  rhs(k, xs, &m1, &s4, k4);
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
  y[7] = s1.F;
  y[8] = s1.x;
  y[9] = s1.e;
  y[10] = s1.arc + 1;
  y[11] = m0.M;
  y[12] = s1.r;
  y[13] = dq2;
}

void hand_step_tangent(const double *x, const double *carry, const double *stages, const hand_constants *k,
                       double *x_next, double *carry_next, double *y) {
  step(x, carry, stages, k, x_next, carry_next, y, 0);
}

void hand_step_sharp(const double *x, const double *carry, const double *stages, const hand_constants *k,
                     double *x_next, double *carry_next, double *y) {
  step(x, carry, stages, k, x_next, carry_next, y, 1);
}
