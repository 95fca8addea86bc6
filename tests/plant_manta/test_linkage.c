/* SPDX-License-Identifier: GPL-3.0-or-later */
/* test_linkage.c - the crank-rocker group: closure, derivatives, time ratio, sigma. */
#include "manta/manta.h"
#include "manta_check.h"

#include <errno.h>
#include <math.h>

#define D2R 0.017453292519943295

/* The vector loop O4 -> A -> P -> O2 -> O4 closes at every crank angle. */
static void test_closure(const manta_linkage *lk)
{
	double worst = 0;
	for (int k = 0; k < 3600; k++) {
		double phi = k * 0.1 * D2R;
		manta_linkage_pose p;
		int rc = manta_linkage_solve(lk, phi, &p);
		CHECK(rc == 0, "no solution at %.1f deg", phi / D2R);
		double th = p.theta_s_rad - lk->mount_rad, ph = phi + lk->phase0_rad;
		double au = lk->rocker_m * cos(th), aw = lk->rocker_m * sin(th);
		double pu = lk->ground_u_m + lk->crank_m * cos(ph);
		double pw = lk->ground_w_m + lk->crank_m * sin(ph);
		double gap = fabs(hypot(au - pu, aw - pw) - lk->coupler_m);
		worst = fmax(worst, gap);
	}
	CHECK(worst < 1e-12, "loop closure residual %.3g m", worst);
}

/* Exact derivatives agree with central differences. */
static void test_derivatives(const manta_linkage *lk)
{
	double worst = 0, h = 1e-6;
	for (int k = 0; k < 360; k += 7) {
		double phi = k * D2R;
		manta_linkage_pose p, a, b;
		manta_linkage_solve(lk, phi, &p);
		manta_linkage_solve(lk, phi + h, &a);
		manta_linkage_solve(lk, phi - h, &b);
		double ds = (a.theta_s_rad - b.theta_s_rad) / (2 * h);
		double dl = remainder(a.theta_l_rad - b.theta_l_rad, 6.283185307179586) / (2 * h);
		worst = fmax(worst, fmax(fabs(ds - p.dtheta_s), fabs(dl - p.dtheta_l)));
	}
	CHECK(worst < 1e-6, "derivative mismatch %.3g", worst);
}

/* The rod angles' rates when the lengths move from G1's design toward G2's
 * (the film's strips between the groups) agree with central differences. */
static void test_length_derivatives(const manta_linkage *g1, const manta_linkage *g2)
{
	double dq[4] = {g2->crank_m - g1->crank_m, g2->coupler_m - g1->coupler_m,
			g2->ground_u_m - g1->ground_u_m, g2->ground_w_m - g1->ground_w_m};
	double worst = 0, h = 1e-6;
	for (int j = 0; j <= 4; j++) {
		double e = 0.25 * j;   /* along the blend: G1 (0) to G2 (1) */
		manta_linkage lk = *g1, a, b;
		double *f[4] = {&lk.crank_m, &lk.coupler_m, &lk.ground_u_m, &lk.ground_w_m};
		for (int i = 0; i < 4; i++)
			*f[i] += e * dq[i];
		a = b = lk;
		double *fa[4] = {&a.crank_m, &a.coupler_m, &a.ground_u_m, &a.ground_w_m};
		double *fb[4] = {&b.crank_m, &b.coupler_m, &b.ground_u_m, &b.ground_w_m};
		for (int i = 0; i < 4; i++)
			*fa[i] += h * dq[i], *fb[i] -= h * dq[i];
		for (int k = 0; k < 360; k += 11) {
			double phi = k * D2R, ds, di;
			manta_linkage_pose pa, pb;
			int rc = manta_linkage_eval_dq(&lk, cos(phi + lk.phase0_rad), sin(phi + lk.phase0_rad),
						       dq, &ds, &di);
			CHECK(rc == 0, "eval_dq failed at %.0f deg, blend %.2f", phi / D2R, e);
			manta_linkage_solve(&a, phi, &pa);
			manta_linkage_solve(&b, phi, &pb);
			double ns = (pa.theta_s_rad - pb.theta_s_rad) / (2 * h);
			double ni = remainder(pa.theta_s_rad + pa.theta_l_rad - pb.theta_s_rad - pb.theta_l_rad,
					      6.283185307179586) / (2 * h);
			worst = fmax(worst, fmax(fabs(ns - ds), fabs(ni - di)));
		}
	}
	CHECK(worst < 1e-6, "length-derivative mismatch %.3g", worst);
	printf("linkage: rod angles' rates along the G1-G2 blend agree with differences to %.1e\n", worst);
}

/* Grashof crank-rocker: the crank is the shortest link and s + l <= p + q. */
static void test_grashof(const manta_linkage *lk)
{
	double g = hypot(lk->ground_u_m, lk->ground_w_m);
	double l[4] = {lk->crank_m, lk->coupler_m, lk->rocker_m, g};
	double s = l[0], big = l[0], sum = 0;
	for (int i = 0; i < 4; i++)
		s = fmin(s, l[i]), big = fmax(big, l[i]), sum += l[i];
	CHECK(s == lk->crank_m, "crank is not the shortest link");
	CHECK(s + big <= sum - s - big, "not Grashof: s + l = %.4f > p + q = %.4f", s + big,
	      sum - s - big);
}

/* One group's properties at its own rod i: G1 at the root (l2 = L2), G2 at the
 * span W (l2 = L2 - k W^2 = 80 mm); the paper's sigma and 0.6:0.4 hold at each. */
static void test_props(const char *name, const manta_linkage *lk, double l1, double l2)
{
	manta_linkage_props pr;
	int rc = manta_linkage_props_eval(lk, l1, l2, 4096, &pr);
	CHECK(rc == 0, "props failed");
	CHECK(fabs(pr.up_fraction - 0.6) < 0.005, "upstroke fraction %.4f, want 0.600", pr.up_fraction);
	CHECK(fabs(pr.sigma_rad / D2R - 72.0) < 1.0, "sigma %.2f deg, want 72", pr.sigma_rad / D2R);
	CHECK(pr.sigma_rad > 0, "B must lag A");
	double mu = fmin(pr.mu_min_rad, 3.141592653589793 - pr.mu_max_rad) / D2R;
	CHECK(mu > 30, "transmission angle down to %.1f deg (design rule: >= 30)", mu);
	CHECK(pr.swing_s_rad / D2R > 30 && pr.swing_s_rad / D2R < 70, "rod f swing %.1f deg",
	      pr.swing_s_rad / D2R);
	CHECK(pr.swing_b_m > 0.12 && pr.swing_b_m < 0.25, "tip B stroke %.3f m", pr.swing_b_m);
	CHECK(fabs(pr.mean_s_rad) < 5 * D2R, "rod f mean %.1f deg, want near level", pr.mean_s_rad / D2R);
	printf("linkage %s (rod i %.0f mm): upstroke %.4f, sigma %.2f deg, f swing %.1f deg, B stroke %.1f mm, mu %.1f..%.1f deg\n",
	       name, l2 * 1e3, pr.up_fraction, pr.sigma_rad / D2R, pr.swing_s_rad / D2R,
	       pr.swing_b_m * 1e3, pr.mu_min_rad / D2R, pr.mu_max_rad / D2R);
}

/* A crank too long to let the loop close is refused at init. */
static void test_refused(void)
{
	static manta_state s;
	manta_params p;
	manta_params_default(&p);
	p.link.crank_m = 0.1;
	CHECK(manta_init(&s, &p, 0.5) == -EINVAL, "a linkage that cannot close was accepted");
	manta_params_default(&p);
	p.link2.crank_m = 0.1;
	CHECK(manta_init(&s, &p, 0.5) == -EINVAL, "a rear group that cannot close was accepted");
	manta_params_default(&p);
	CHECK(manta_init(&s, &p, 0.5) == 0, "the default linkage was refused");
}

int main(void)
{
	manta_params p;
	test_refused();
	manta_params_default(&p);
	const manta_linkage *g[2] = {&p.link, &p.link2};
	for (int i = 0; i < 2; i++) {
		test_closure(g[i]);
		test_derivatives(g[i]);
		test_grashof(g[i]);
	}
	test_length_derivatives(&p.link, &p.link2);
	double w = p.fin.w_m;
	test_props("G1", &p.link, p.fin.l1_m, p.fin.l2_m);
	test_props("G2", &p.link2, p.fin.l1_m, p.fin.l2_m - p.fin.k_per_m * w * w);
	return CHECK_DONE();
}
