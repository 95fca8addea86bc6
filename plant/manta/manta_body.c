/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * manta_body.c - rigid body of Eqs. (25)-(29) in Fossen's matrix form
 *     M nu_dot + C(nu) nu = tau,   M = M_RB(m, r_g) + M_A,
 * so that the reservoirs' centre-of-gravity shift and the added-mass extension
 * enter the left-hand side exactly; with r_g = 0 and M_A = 0 it is the
 * paper's Eq. (27).
 */
#include "manta/manta_internal.h"
#include "manta/manta_body.h"
#include "manta/manta_vec.h"

#include <math.h>
#include <string.h>

void manta_body_drag(const manta_params *p, const double v_b[3], const double w_b[3],
		     double f_b[3], double m_b[3])
{
	const manta_body_params *b = &p->body;
	double v2 = v3_dot(v_b, v_b);
	double sb = 0;
	if (v2 > 0) {
		for (int j = 0; j < 3; j++)
			sb += b->area_m2[j] * b->cd_axis[j] * v_b[j] * v_b[j] / v2;   /* V^T A V, unit V */
	}
	double ds = p->ext.drag_scale;
	double k = -0.5 * b->rho_kgpm3 * b->cb * ds * sb * sqrt(v2);
	for (int j = 0; j < 3; j++) {
		f_b[j] = k * v_b[j];
		m_b[j] = -b->cm_nms[j] * ds * w_b[j];
	}
}

/* Mass properties at the current reservoir fill. */
void manta_mass_props(const manta_params *p, const double fill[2], manta_mass *mp)
{
	const manta_body_params *b = &p->body;
	double mr[3] = {0, 0, 0};
	mp->m_kg = b->mass_kg;
	memset(mp->i_o, 0, sizeof mp->i_o);
	for (int j = 0; j < 3; j++)
		mp->i_o[4 * j] = b->j_kgm2[j];
	for (int r = 0; r < 2; r++) {
		double dm = b->rho_kgpm3 * b->res_vmax_m3 * (fill[r] - b->res_fill0);
		const double *x = b->res_b_m[r];
		double x2 = v3_dot(x, x);
		mp->m_kg += dm;
		v3_axpy(mr, dm, x, mr);
		for (int i = 0; i < 3; i++)
			for (int j = 0; j < 3; j++)
				mp->i_o[3 * i + j] += dm * ((i == j) * x2 - x[i] * x[j]);
	}
	for (int j = 0; j < 3; j++)
		mp->r_g_m[j] = mr[j] / mp->m_kg;
}

/* Solve the 6x6 system a x = y in place (partial pivoting); a is destroyed. */
static void solve6(double a[6][6], double y[6])
{
	for (int c = 0; c < 6; c++) {
		int piv = c;
		for (int r = c + 1; r < 6; r++)
			if (fabs(a[r][c]) > fabs(a[piv][c]))
				piv = r;
		if (piv != c) {
			for (int k = 0; k < 6; k++) {
				double t = a[c][k];
				a[c][k] = a[piv][k], a[piv][k] = t;
			}
			double t = y[c];
			y[c] = y[piv], y[piv] = t;
		}
		for (int r = c + 1; r < 6; r++) {
			double f = a[r][c] / a[c][c];
			for (int k = c; k < 6; k++)
				a[r][k] -= f * a[c][k];
			y[r] -= f * y[c];
		}
	}
	for (int c = 5; c >= 0; c--) {
		for (int k = c + 1; k < 6; k++)
			y[c] -= a[c][k] * y[k];
		y[c] /= a[c][c];
	}
}

/* Build M = M_RB + M_A (Fossen 2011, Eqs. (3.44), (6.47)). */
static void mass_matrix(const manta_mass *mp, const double am[6], double a[6][6])
{
	double m = mp->m_kg;
	const double *r = mp->r_g_m;
	double s[9] = {0, -r[2], r[1], r[2], 0, -r[0], -r[1], r[0], 0};  /* S(r_g) */
	memset(a, 0, 36 * sizeof(double));
	for (int i = 0; i < 3; i++) {
		a[i][i] = m + am[i];
		for (int j = 0; j < 3; j++) {
			a[i][3 + j] = -m * s[3 * i + j];
			a[3 + i][j] = m * s[3 * i + j];
			a[3 + i][3 + j] = mp->i_o[3 * i + j] + (i == j) * am[3 + i];
		}
	}
}

void manta_body_accel(const manta_params *p, const manta_mass *mp, const double v[3],
		      const double w[3], const double f[3], const double mo[3],
		      double vdot[3], double wdot[3])
{
	const double *am = p->ext.added_mass;
	const double *r = mp->r_g_m;
	double m = mp->m_kg, a[6][6], y[6], t[3], wv[3], wr[3], wwr[3], jw[3];
	double av[3] = {am[0] * v[0], am[1] * v[1], am[2] * v[2]};
	double aw[3] = {am[3] * w[0], am[4] * w[1], am[5] * w[2]};
	v3_cross(w, v, wv);
	v3_cross(w, r, wr);
	v3_cross(w, wr, wwr);
	m3_mul(mp->i_o, w, jw);
	for (int j = 0; j < 3; j++)
		y[j] = f[j] - m * (wv[j] + wwr[j]);
	v3_cross(w, av, t);                 /* added-mass Coriolis, linear part */
	for (int j = 0; j < 3; j++)
		y[j] -= t[j];
	v3_cross(w, jw, t);
	for (int j = 0; j < 3; j++)
		y[3 + j] = mo[j] - t[j];
	v3_cross(r, wv, t);
	for (int j = 0; j < 3; j++)
		y[3 + j] -= m * t[j];
	v3_cross(v, av, t);                 /* Munk moment */
	for (int j = 0; j < 3; j++)
		y[3 + j] -= t[j];
	v3_cross(w, aw, t);
	for (int j = 0; j < 3; j++)
		y[3 + j] -= t[j];
	mass_matrix(mp, am, a);
	solve6(a, y);
	for (int j = 0; j < 3; j++)
		vdot[j] = y[j], wdot[j] = y[3 + j];
}
