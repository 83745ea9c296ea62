/* Vectors of FS_LANES doubles (GCC vector extensions) for the generated *_fast_lanes steps: one
 * stance per lane, every lane through the same operations (derive/c_printer.py, flavour Lanes).
 *
 * fs_vd holds doubles, fs_vl the masks that comparisons give (all bits set where true).
 * fs_sin and fs_cos reduce by multiples of pi/2 (Cody-Waite, three parts) and evaluate the
 * fdlibm kernel polynomials on [-pi/4, pi/4], branch-free, with the macros of numerics.h (the one
 * copy of the constants, which the scalar footsim_sin and footsim_cos use too): within an ulp or
 * two of libm's for the foot angles of a stance (|x| < 1e5). Compile with -O3 -march=native
 * -fno-math-errno.
 */
#ifndef FOOTSIM_VECTOR_LANES_H
#define FOOTSIM_VECTOR_LANES_H

#include <math.h>

#include "numerics.h"

#ifndef FS_LANES
#if defined(__AVX512F__)
#define FS_LANES 8
#else
#define FS_LANES 4
#endif
#endif

typedef double fs_vd __attribute__((vector_size(8 * FS_LANES)));
typedef long fs_vl __attribute__((vector_size(8 * FS_LANES)));

#define FS_V(x) ((fs_vd){0} + (x)) /* a scalar on every lane */
#define FS_CAT2(name, width) name##_lanes##width
#define FS_CAT(name, width) FS_CAT2(name, width)
#define FS_LANES_NAME(name) FS_CAT(name, FS_LANES) /* name_lanes4, name_lanes8 */
#define FS_INLINE static inline __attribute__((always_inline))

FS_INLINE fs_vd fs_sel(fs_vl m, fs_vd a, fs_vd b) { return (fs_vd)((m & (fs_vl)a) | (~m & (fs_vl)b)); }

FS_INLINE fs_vd fs_b2d(fs_vl m) { return fs_sel(m, FS_V(1.0), FS_V(0.0)); }

#define FS_MAP1(name, fn)                                         \
  FS_INLINE fs_vd fs_##name(fs_vd x) {                            \
    fs_vd r;                                                      \
    for (int i = 0; i < FS_LANES; ++i) r[i] = fn(x[i]);           \
    return r;                                                     \
  }
FS_MAP1(sqrt, __builtin_sqrt)
FS_MAP1(fabs, __builtin_fabs)
FS_MAP1(floor, __builtin_floor)
FS_MAP1(tan, tan)
FS_MAP1(atan, atan)
FS_MAP1(tanh, tanh)
FS_MAP1(exp, exp)
FS_MAP1(log, log)
#undef FS_MAP1

FS_INLINE fs_vd fs_pow(fs_vd x, fs_vd y) {
  fs_vd r;
  for (int i = 0; i < FS_LANES; ++i) r[i] = pow(x[i], y[i]);
  return r;
}

/* sin and cos of x, reduced to r in [-pi/4, pi/4] with x = k pi/2 + r: numerics.h's kernel on every lane. */
FS_INLINE void fs_sincos(fs_vd x, fs_vd *s, fs_vd *c) {
  fs_vd k = FOOTSIM_QUADRANT(x);
  fs_vd r = FOOTSIM_REDUCE(x, k);
  fs_vd z = r * r;
  fs_vd sr = FOOTSIM_SIN_KERNEL(r, z);
  fs_vd cr = FOOTSIM_COS_KERNEL(z);
  fs_vl q = __builtin_convertvector(k, fs_vl) & 3;
  fs_vl swap = (q & 1) != 0, sneg = (q & 2) != 0, cneg = ((q + 1) & 2) != 0;
  fs_vd sv = fs_sel(swap, cr, sr), cv = fs_sel(swap, sr, cr);
  *s = fs_sel(sneg, -sv, sv);
  *c = fs_sel(cneg, -cv, cv);
}

FS_INLINE fs_vd fs_sin(fs_vd x) {
  fs_vd s, c;
  fs_sincos(x, &s, &c);
  return s;
}

FS_INLINE fs_vd fs_cos(fs_vd x) {
  fs_vd s, c;
  fs_sincos(x, &s, &c);
  return c;
}

#endif /* FOOTSIM_VECTOR_LANES_H */
