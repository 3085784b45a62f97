/* Python's random.Random (CPython's MT19937, random() and gauss()) for an integer seed, bit for bit, so that the
   native ArmPlant draws the same encoder noise as arm_dynamics.Encoder. */
#ifndef PYTHON_RANDOM_H
#define PYTHON_RANDOM_H

#include <stdint.h>

typedef struct {
    uint32_t mt[624];
    int index;
    int has_gauss_next;
    double gauss_next;
} PythonRandom;

/* random.Random(seed): CPython seeds with the 32-bit words of |seed| through init_by_array */
void python_random_seed(PythonRandom *r, int32_t seed);

/* random.random(): 53-bit uniform in [0, 1) */
double python_random_random(PythonRandom *r);

/* random.gauss(mu, sigma): Box-Muller pairs, the second value kept for the next call */
double python_random_gauss(PythonRandom *r, double mu, double sigma);

#endif
