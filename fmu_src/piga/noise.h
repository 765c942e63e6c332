/* Seeded, reproducible Gaussian noise for the pickoff and the encoder (off by default). */
#ifndef PIGA_NOISE_H
#define PIGA_NOISE_H

#include <stdint.h>

/* The generator's whole state: one 64-bit word, so FMU states can carry it. */
typedef struct { uint64_t state; } NoiseGenerator;

void noise_seed(NoiseGenerator *g, int32_t seed);
/* A standard normal deviate (Box-Muller on two splitmix64 uniforms). */
double noise_normal(NoiseGenerator *g);

#endif
