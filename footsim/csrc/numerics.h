/* sin and cos for the generated code, the same operations as lanes.h's fs_sincos on one double.
 *
 * x = k pi/2 + r (k the nearest integer, Cody-Waite reduction in three parts), the fdlibm kernel
 * polynomials on [-pi/4, pi/4], the quadrant by selects: within an ulp or two of libm's for
 * |x| < 1e5, and branch-free, so that a scalar step and its lanes (compiled without contraction,
 * -ffp-contract=off) agree bit for bit.
 */
#ifndef FOOTSIM_NUMERICS_H
#define FOOTSIM_NUMERICS_H

static inline void footsim_sincos(double x, double *s, double *c) {
  const double magic = 6755399441055744.0; /* 1.5 2^52: adding it rounds to an integer */
  double k = (x * 0.63661977236758134308 + magic) - magic;
  double r = ((x - k * 1.57079632673412561417e+00) - k * 6.07710050630396597660e-11) - k * 2.02226624879595063154e-21;
  double z = r * r;
  double sr = r + r * z * (-1.66666666666666324348e-01 +
                           z * (8.33333333332248946124e-03 +
                                z * (-1.98412698298579493134e-04 +
                                     z * (2.75573137070700676789e-06 +
                                          z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10)))));
  double cr = 1.0 - 0.5 * z + z * z * (4.16666666666666019037e-02 +
                                       z * (-1.38888888888741095749e-03 +
                                            z * (2.48015872894767294178e-05 +
                                                 z * (-2.75573143513906633035e-07 +
                                                      z * (2.08757232129817482790e-09 +
                                                           z * -1.13596475577881948265e-11)))));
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

#endif /* FOOTSIM_NUMERICS_H */
