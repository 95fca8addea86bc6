/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * test_convergence.c - the film strips converge: the cycle-mean fin force at a
 * fixed swimming speed approaches its fine-strip limit at the midpoint rule's
 * second order, and the default strip count is within 1 % of it.
 */
#include "manta/manta.h"
#include "manta_check.h"

#include <math.h>
#include <string.h>

#define TWO_PI 6.283185307179586

/* Mean thrust and mean |vertical force| over one crank turn, 1.0 Hz, 45 deg,
 * body moving at 0.3 m/s. */
static void cycle_force(int n, double *fx, double *fz)
{
	manta_params p;
	manta_params_default(&p);
	p.fin.n_strips = n;
	manta_x x;
	memset(&x, 0, sizeof x);
	x.q_wb[0] = 1;
	x.v_b_mps[0] = 0.3;
	double psi[2] = {0, 0}, psid[2] = {0, 0}, f[3], m[3], q[4];
	*fx = *fz = 0;
	int k_n = 720;
	for (int k = 0; k < k_n; k++) {
		double phi = TWO_PI * k / k_n;
		for (int s = 0; s < 2; s++) {
			x.crank_rad[2 * s] = phi + 0.25 * TWO_PI / 2;   /* beta 45 deg */
			x.crank_rad[2 * s + 1] = phi;
			x.crank_radps[2 * s] = x.crank_radps[2 * s + 1] = TWO_PI;
		}
		manta_fin_wrench(&p, &x, psi, psid, f, m, q);
		*fx += f[0] / k_n, *fz += fabs(f[2]) / k_n;
	}
}

int main(void)
{
	static const int ns[] = {2, 4, 8, 16, 32, 64};
	double fx[6], fz[6];
	for (int i = 0; i < 6; i++)
		cycle_force(ns[i], &fx[i], &fz[i]);
	for (int i = 0; i < 6; i++)
		printf("strips %2d: thrust %.5f N (%+.3f %%), |Fz| %.5f N (%+.3f %%)\n", ns[i], fx[i],
		       100 * (fx[i] / fx[5] - 1), fz[i], 100 * (fz[i] / fz[5] - 1));
	double e4 = fabs(fx[1] - fx[5]), e8 = fabs(fx[2] - fx[5]), e16 = fabs(fx[3] - fx[5]);
	CHECK(e8 < e4 && e16 < e8, "thrust error must shrink: %.3g %.3g %.3g", e4, e8, e16);
	CHECK(e4 / e16 > 8, "second-order convergence expected: e4/e16 = %.2f", e4 / e16);
	manta_params p;
	manta_params_default(&p);
	int d = 0;
	while (d < 6 && ns[d] != p.fin.n_strips)
		d++;
	CHECK(d < 6, "default strip count %d not in the study", p.fin.n_strips);
	if (d < 6) {
		CHECK(fabs(fx[d] / fx[5] - 1) < 0.01, "default thrust off by %.3f %%",
		      100 * (fx[d] / fx[5] - 1));
		CHECK(fabs(fz[d] / fz[5] - 1) < 0.01, "default |Fz| off by %.3f %%",
		      100 * (fz[d] / fz[5] - 1));
	}
	return CHECK_DONE();
}
