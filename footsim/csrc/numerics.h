/* sin and cos for the generated code, and their kernel, the one copy of its constants: lanes.h
 * builds its vector fs_sincos from the same macros, so that the scalar step and its lanes
 * (compiled without contraction, -ffp-contract=off) run the same operations and agree bit for bit.
 *
 * x = k pi/2 + r (k the nearest integer, Cody-Waite reduction in three parts), the fdlibm kernel
 * polynomials on [-pi/4, pi/4], the quadrant by selects: within an ulp or two of libm's for
 * |x| < 1e5, and branch-free. The macros take a double or a GCC vector of doubles.
 */
#ifndef FOOTSIM_NUMERICS_H
#define FOOTSIM_NUMERICS_H

/* k, the integer nearest x / (pi/2): adding 1.5 2^52 rounds to an integer. */
#define FOOTSIM_QUADRANT(x) (((x) * 0.63661977236758134308 + 6755399441055744.0) - 6755399441055744.0)

/* r = x - k pi/2, pi/2 in three parts. */
#define FOOTSIM_REDUCE(x, k) \
  ((((x) - (k) * 1.57079632673412561417e+00) - (k) * 6.07710050630396597660e-11) - (k) * 2.02226624879595063154e-21)

/* sin(r) and cos(r) on [-pi/4, pi/4], z = r * r. */
#define FOOTSIM_SIN_KERNEL(r, z)                                                          \
  ((r) + (r) * (z) * (-1.66666666666666324348e-01 +                                       \
                      (z) * (8.33333333332248946124e-03 +                                 \
                             (z) * (-1.98412698298579493134e-04 +                         \
                                    (z) * (2.75573137070700676789e-06 +                   \
                                           (z) * (-2.50507602534068634195e-08 +           \
                                                  (z) * 1.58969099521155010221e-10))))))
#define FOOTSIM_COS_KERNEL(z)                                                             \
  (1.0 - 0.5 * (z) + (z) * (z) * (4.16666666666666019037e-02 +                            \
                                  (z) * (-1.38888888888741095749e-03 +                    \
                                         (z) * (2.48015872894767294178e-05 +              \
                                                (z) * (-2.75573143513906633035e-07 +      \
                                                       (z) * (2.08757232129817482790e-09 + \
                                                              (z) * -1.13596475577881948265e-11))))))

static inline void footsim_sincos(double x, double *s, double *c) {
  double k = FOOTSIM_QUADRANT(x);
  double r = FOOTSIM_REDUCE(x, k);
  double z = r * r;
  double sr = FOOTSIM_SIN_KERNEL(r, z);
  double cr = FOOTSIM_COS_KERNEL(z);
  long q = (long)k & 3;
  double sv = (q & 1) ? cr : sr, cv = (q & 1) ? sr : cr;
  *s = (q & 2) ? -sv : sv;
  *c = ((q + 1) & 2) ? -cv : cv;
}

static inline double footsim_sin(double x) {
  double s, c;
  footsim_sincos(x, &s, &c);
  return s;
}

static inline double footsim_cos(double x) {
  double s, c;
  footsim_sincos(x, &s, &c);
  return c;
}

/* sqrt as the one instruction sqrtsd where GCC or clang compile for SSE2 (correctly rounded, as
 * sqrt; without libm's test of the argument for errno, a compare and a branch at each root), sqrt
 * elsewhere. */
#if defined(__SSE2__) && defined(__GNUC__)
static inline double footsim_sqrt(double x) {
  double r;
  __asm__("sqrtsd %1, %0" : "=x"(r) : "xm"(x));
  return r;
}
#else
#include <math.h>
static inline double footsim_sqrt(double x) { return sqrt(x); }
#endif

#endif /* FOOTSIM_NUMERICS_H */
