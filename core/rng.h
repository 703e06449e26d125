/* emofap core: the project's pseudo-random numbers, in one place (header-only, no state of
 * its own: the caller owns a uint64_t). Deterministic across platforms for a given seed.
 *
 *   uint64_t s = ef_rng_seed(seed);            any seed, including 0
 *   double u = ef_rng_uniform(&s);             [0, 1), 53 bits
 *   double z = ef_rng_normal(&s);              N(0, 1), Box-Muller
 *
 * The generator is splitmix64 (Steele, Lea & Flood 2014; the trainer's k-means++ seeding).
 * The two other generators the tree used are kept, bit-identical, for the code whose output
 * (simulated corpora, fixed test fixtures) depends on their exact sequences:
 * xorshift64* (Vigna 2016; the simulator) and Marsaglia's xorshift64 (13, 7, 17; the tests). */
#ifndef EF_CORE_RNG_H
#define EF_CORE_RNG_H

#include <math.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* splitmix64: the next 64 random bits; advances *s. Any state is valid. */
static inline uint64_t ef_rng_next(uint64_t *s)
{
    uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* A state from a seed (the seed itself: splitmix64 accepts any state). */
static inline uint64_t ef_rng_seed(uint64_t seed) { return seed; }

/* 64 random bits -> [0, 1) with 53 bits. */
static inline double ef_rng_u53(uint64_t bits) { return (double)(bits >> 11) * (1.0 / 9007199254740992.0); }

static inline double ef_rng_uniform(uint64_t *s) { return ef_rng_u53(ef_rng_next(s)); }

/* xorshift64* (12, 25, 27; multiplier 2685821657736338717). *s must not be 0. */
static inline uint64_t ef_rng_next_xorshift64star(uint64_t *s)
{
    *s ^= *s >> 12;
    *s ^= *s << 25;
    *s ^= *s >> 27;
    return *s * 2685821657736338717ull;
}

/* Marsaglia's xorshift64 (13, 7, 17); returns the new state. *s must not be 0. */
static inline uint64_t ef_rng_next_xorshift64(uint64_t *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    return *s;
}

/* A standard normal from two uniforms (Box-Muller, cosine branch); u is floored at 1e-300. */
static inline double ef_rng_box_muller(double u, double v)
{
    if (u < 1e-300) u = 1e-300;
    return sqrt(-2 * log(u)) * cos(6.283185307179586 * v);
}

static inline double ef_rng_normal(uint64_t *s)
{
    const double u = ef_rng_uniform(s), v = ef_rng_uniform(s);
    return ef_rng_box_muller(u, v);
}

#ifdef __cplusplus
}
#endif
#endif
