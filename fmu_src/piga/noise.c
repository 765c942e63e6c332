#include <math.h>

#include "noise.h"

/* splitmix64 (Steele, Lea, Flood 2014): tiny, statistically good for this use, and its state
 * is a single counter. */
static uint64_t next64(NoiseGenerator *g)
{
    uint64_t z = (g->state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* uniform in (0, 1]: never 0, so the logarithm below is finite */
static double uniform(NoiseGenerator *g)
{
    return ((double)(next64(g) >> 11) + 1.0) * (1.0 / 9007199254740992.0);
}

void noise_seed(NoiseGenerator *g, int32_t seed)
{
    g->state = (uint64_t)(uint32_t)seed * 0xD1B54A32D192ED03ull + 1u;
}

double noise_normal(NoiseGenerator *g)
{
    static const double two_pi = 6.283185307179586;
    const double r = sqrt(-2.0 * log(uniform(g)));
    return r * cos(two_pi * uniform(g));
}
