/* CPython's Modules/_randommodule.c (MT19937 by Matsumoto and Nishimura) and Lib/random.py's gauss(), as far as
   an integer seed and gauss() need them. */
#include <math.h>
#include <stdint.h>

#include "python_random.h"

#define N 624
#define M 397

static void init_genrand(PythonRandom *r, uint32_t s) {
    r->mt[0] = s;
    for (int i = 1; i < N; i++) r->mt[i] = 1812433253U * (r->mt[i - 1] ^ (r->mt[i - 1] >> 30)) + (uint32_t)i;
    r->index = N;
}

static void init_by_array(PythonRandom *r, const uint32_t key[], int length) {
    int i = 1, j = 0;
    init_genrand(r, 19650218U);
    for (int k = N > length ? N : length; k; k--) {
        r->mt[i] = (r->mt[i] ^ ((r->mt[i - 1] ^ (r->mt[i - 1] >> 30)) * 1664525U)) + key[j] + (uint32_t)j;
        i++, j++;
        if (i >= N) r->mt[0] = r->mt[N - 1], i = 1;
        if (j >= length) j = 0;
    }
    for (int k = N - 1; k; k--) {
        r->mt[i] = (r->mt[i] ^ ((r->mt[i - 1] ^ (r->mt[i - 1] >> 30)) * 1566083941U)) - (uint32_t)i;
        i++;
        if (i >= N) r->mt[0] = r->mt[N - 1], i = 1;
    }
    r->mt[0] = 0x80000000U;
}

static uint32_t genrand_uint32(PythonRandom *r) {
    static const uint32_t mag01[2] = {0x0U, 0x9908b0dfU};
    uint32_t y;
    if (r->index >= N) {
        int kk;
        for (kk = 0; kk < N - M; kk++) {
            y = (r->mt[kk] & 0x80000000U) | (r->mt[kk + 1] & 0x7fffffffU);
            r->mt[kk] = r->mt[kk + M] ^ (y >> 1) ^ mag01[y & 0x1U];
        }
        for (; kk < N - 1; kk++) {
            y = (r->mt[kk] & 0x80000000U) | (r->mt[kk + 1] & 0x7fffffffU);
            r->mt[kk] = r->mt[kk + (M - N)] ^ (y >> 1) ^ mag01[y & 0x1U];
        }
        y = (r->mt[N - 1] & 0x80000000U) | (r->mt[0] & 0x7fffffffU);
        r->mt[N - 1] = r->mt[M - 1] ^ (y >> 1) ^ mag01[y & 0x1U];
        r->index = 0;
    }
    y = r->mt[r->index++];
    y ^= (y >> 11);
    y ^= (y << 7) & 0x9d2c5680U;
    y ^= (y << 15) & 0xefc60000U;
    y ^= (y >> 18);
    return y;
}

/* The generator of the last seed, copied instead of seeded again (init_by_array is ~1900 dependent steps, 4 us: a
   sweep's runs mostly share their seed). One per process; a thread that finds it in use by another just seeds. */
#if defined(__STDC_VERSION__) && __STDC_VERSION__ >= 201112L && !defined(__STDC_NO_ATOMICS__)
#include <stdatomic.h>
#define SEED_CACHE 1
static atomic_flag seed_cache_busy = ATOMIC_FLAG_INIT;
static PythonRandom seeded;
static int32_t seeded_with;
static int seeded_valid;
#endif

void python_random_seed(PythonRandom *r, int32_t seed) {
#ifdef SEED_CACHE
    if (!atomic_flag_test_and_set_explicit(&seed_cache_busy, memory_order_acquire)) {
        int hit = seeded_valid && seeded_with == seed;
        if (hit) *r = seeded;
        atomic_flag_clear_explicit(&seed_cache_busy, memory_order_release);
        if (hit) return;
    }
#endif
    uint32_t key[1] = {seed < 0 ? (uint32_t)(-(int64_t)seed) : (uint32_t)seed}; /* |seed| fits 32 bits */
    init_by_array(r, key, 1);
    r->has_gauss_next = 0;
    r->gauss_next = 0.0;
#ifdef SEED_CACHE
    if (!atomic_flag_test_and_set_explicit(&seed_cache_busy, memory_order_acquire)) {
        seeded = *r, seeded_with = seed, seeded_valid = 1;
        atomic_flag_clear_explicit(&seed_cache_busy, memory_order_release);
    }
#endif
}

double python_random_random(PythonRandom *r) {
    uint32_t a = genrand_uint32(r) >> 5, b = genrand_uint32(r) >> 6;
    return (a * 67108864.0 + b) * (1.0 / 9007199254740992.0);
}

double python_random_gauss(PythonRandom *r, double mu, double sigma) {
    double z;
    if (r->has_gauss_next) {
        z = r->gauss_next;
        r->has_gauss_next = 0;
    } else {
        const double two_pi = 2.0 * 3.141592653589793;
        double x2pi = python_random_random(r) * two_pi;
        double g2rad = sqrt(-2.0 * log(1.0 - python_random_random(r)));
        z = cos(x2pi) * g2rad;
        r->gauss_next = sin(x2pi) * g2rad;
        r->has_gauss_next = 1;
    }
    return mu + z * sigma;
}
