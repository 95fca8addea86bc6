/* SPDX-License-Identifier: GPL-3.0-or-later */
/* rng.c - xoshiro256** (Blackman & Vigna), seeded by splitmix64. */
#include "plant.h"

#include <math.h>

static uint64_t splitmix64(uint64_t *x)
{
	uint64_t z = (*x += 0x9e3779b97f4a7c15ULL);
	z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
	z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
	return z ^ (z >> 31);
}

static uint64_t rotl(uint64_t x, int k)
{
	return (x << k) | (x >> (64 - k));
}

void plant_rng_seed(plant_rng *r, uint64_t seed)
{
	for (int i = 0; i < 4; i++)
		r->s[i] = splitmix64(&seed);
}

uint64_t plant_rng_next(plant_rng *r)
{
	uint64_t *s = r->s;
	uint64_t result = rotl(s[1] * 5, 7) * 9;
	uint64_t t = s[1] << 17;
	s[2] ^= s[0];
	s[3] ^= s[1];
	s[1] ^= s[2];
	s[0] ^= s[3];
	s[2] ^= t;
	s[3] = rotl(s[3], 45);
	return result;
}

double plant_rng_uniform(plant_rng *r)
{
	return (double)(plant_rng_next(r) >> 11) * 0x1.0p-53;
}

/* Box-Muller without caching, so the stream depends only on the call count. */
double plant_rng_normal(plant_rng *r)
{
	double u1 = 1.0 - plant_rng_uniform(r); /* (0, 1] */
	double u2 = plant_rng_uniform(r);
	return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}
