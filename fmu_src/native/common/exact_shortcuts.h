/* Shortcuts that leave every result unchanged bit for bit (IEEE 754 doubles, any rounding direction): the native
   twins give the Python twins' outputs exactly, and skip only work whose result is known without doing it. */
#ifndef PHD_COSIM_EXACT_SHORTCUTS_H
#define PHD_COSIM_EXACT_SHORTCUTS_H

#include <math.h>

/* 1 when a - k*f(v) and a + k*f(v) are a itself for every finite f(v) (f: sin, cos, the identity, ...; finite for
   a finite v), so f need not be evaluated: k is +-0 and v finite make the product a signed zero, and a finite
   nonzero a is exact under adding or subtracting a zero. A zero a is left out (its sign can change: -0 - -0 = +0),
   and so are an infinite or NaN a and a non-finite v (a NaN there must propagate as the full expression's). */
static inline int adds_only_a_zero(double a, double k, double v) {
    return k == 0.0 && isfinite(v) && isfinite(a) && a != 0.0;
}

#endif
