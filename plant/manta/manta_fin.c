/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * manta_fin.c - the film of one pectoral fin as N strips (Eqs. (10)-(24)).
 *
 * Strip k sits at s = (k + 1/2) W / N between G1 (s = 0, front) and G2
 * (s = W).  Its imaginary rod group, of crank, coupler and crank pivot
 * blended linearly between the two groups' designs, turns at the crank angle interpolated
 * between the two real cranks, phi(s) = phi1 - (s/W) beta with
 * beta = phi1 - phi2 (assumption 3 of the paper, Eqs. (10)-(11)), so the
 * fluid's work on the strip is shared between the two cranks with weights
 * 1 - s/W and s/W (virtual work, exact for the lumped strip).
 * Each strip has two film elements: 1 between the hinge line I0 and curve I1
 * (rod f), 2 between I1 and I2 (rod i).  The Morison normal force of Eq. (22)
 * acts at the element's mid-rod point P_i of Eqs. (20)-(21), along the film
 * normal of Eq. (23).  Fluid at rest; only the normal force (paper's choice).
 */
#include "manta/manta_internal.h"
#include "manta/manta_vec.h"

#include <math.h>
#include <string.h>

#define TWO_PI 6.283185307179586

/* Geometry of one strip in the fin frame (body-aligned, origin at the pivot). */
typedef struct strip_geo {
	double m[2][3];    /* element mid-rod points */
	double dm[2][3];   /* d m / d phi(s) */
	double rod[2][3];  /* rod vectors L1 e1, l2 e2 */
	double t[3][3];    /* tangents of I0, I1, I2 along s */
	double tu[3][3];   /* the same, unit */
} strip_geo;

/* Normal-force coefficient with the film-slack extension (neutral: gain 0). */
static double slack_factor(const manta_ext_params *e, double beta)
{
	if (e->slack_gain == 0.0 || e->slack_beta_rad <= 0.0)
		return 1.0;
	double r = beta / e->slack_beta_rad;
	return 1.0 - e->slack_gain * exp(-r * r);
}

/* Build the strip's rods, mid points, their crank derivatives and tangents. */
static void strip_build(const manta_fin_params *f, double side_y, double s,
			const manta_linkage_vec *lp, double dsa, double dsb, strip_geo *g)
{
	double c2 = lp->cs, s2 = lp->ss, c23 = lp->ci, s23 = lp->si;
	double l2 = f->l2_m - f->k_per_m * s * s, dl2 = -2.0 * f->k_per_m * s;
	double e1[3] = {0, side_y * c2, -s2}, d1[3] = {0, -side_y * s2, -c2};
	double e2[3] = {0, side_y * c23, -s23}, d2[3] = {0, -side_y * s23, -c23};
	double h[3] = {0.5 * f->w_m - s, 0, 0};
	double da = lp->ds, db = lp->di;
	double a[3];
	v3_axpy(h, f->l1_m, e1, a);
	v3_axpy(h, 0.5 * f->l1_m, e1, g->m[0]);
	v3_axpy(a, 0.5 * l2, e2, g->m[1]);
	for (int j = 0; j < 3; j++) {
		g->dm[0][j] = 0.5 * f->l1_m * d1[j] * da;
		g->dm[1][j] = f->l1_m * d1[j] * da + 0.5 * l2 * d2[j] * db;
		g->rod[0][j] = f->l1_m * e1[j];
		g->rod[1][j] = l2 * e2[j];
	}
	v3_set(g->t[0], -1, 0, 0);
	v3_axpy(g->t[0], f->l1_m * dsa, d1, g->t[1]);
	for (int j = 0; j < 3; j++)
		g->t[2][j] = g->t[1][j] + dl2 * e2[j] + l2 * d2[j] * dsb;
	v3_set(g->tu[0], -1, 0, 0);   /* the hinge line: a unit vector already */
	for (int i = 1; i < 3; i++)
		v3_unit(g->t[i], g->tu[i]);
}

/* Film normal of Eq. (23) and element area l_i ds / cos(gamma_i) per unit ds. */
static double element_normal(const strip_geo *g, int i, double cr, double ce, double n[3])
{
	const double *tr = g->tu[i], *te = g->tu[i + 1];
	double mix[3], tm[3], a[3];
	for (int j = 0; j < 3; j++) {
		mix[j] = cr * tr[j] + ce * te[j];
		tm[j] = 0.5 * (g->t[i][j] + g->t[i + 1][j]);
	}
	v3_cross(g->rod[i], mix, n);
	v3_unit(n, n);
	v3_cross(g->rod[i], tm, a);
	return v3_norm(a);
}

typedef struct side_ctx {
	double cps, sps, psidot;  /* horizontal DOF rotation and its rate */
	double piv[3];            /* pivot in the body frame */
	const double *v_b, *w_b;
} side_ctx;

/* Force of one element; accumulates the wrench and returns dF . d r / d phi. */
static double element_force(const manta_params *p, const side_ctx *c, const strip_geo *g,
			    int i, double phidot, double area, double slack, double f[3], double m[3])
{
	const manta_fin_params *fp = &p->fin;
	double n[3], r[3], rel[3], vel[3], dmr[3], t[3], mr[3];
	double da = element_normal(g, i, fp->cr[i], fp->ce[i], n) * area;
	v3_rotz(c->cps, c->sps, n, n);
	v3_rotz(c->cps, c->sps, g->m[i], mr);
	v3_axpy(c->piv, 1.0, mr, r);
	v3_rotz(c->cps, c->sps, g->dm[i], dmr);
	v3_cross(c->w_b, r, vel);
	for (int j = 0; j < 3; j++)
		rel[j] = c->v_b[j] + vel[j] + dmr[j] * phidot;
	rel[0] -= c->psidot * mr[1];
	rel[1] += c->psidot * mr[0];
	double vn = fp->cp[i] * v3_dot(rel, n);
	double k = -0.5 * p->body.rho_kgpm3 * fp->cn[i] * slack * fabs(vn) * vn * da;
	double df[3] = {k * n[0], k * n[1], k * n[2]};
	v3_axpy(f, 1.0, df, f);
	v3_cross(r, df, t);
	v3_axpy(m, 1.0, t, m);
	return v3_dot(df, dmr);
}

void manta_fin_side(const manta_params *p, const manta_linkage_rot *rot, int side,
		    const manta_x *x, double psi_rad, double psi_radps, double f_b[3], double m_b[3],
		    double q_crank[2])
{
	const manta_fin_params *fp = &p->fin;
	double sy = side ? 1.0 : -1.0;
	const double *phi = &x->crank_rad[2 * side], *phid = &x->crank_radps[2 * side];
	side_ctx c = {cos(psi_rad), sin(psi_rad), psi_radps,
		      {fp->pivot_b_m[0], sy * fp->pivot_b_m[1], fp->pivot_b_m[2]},
		      x->v_b_mps, x->w_b_radps};
	double beta = remainder(phi[0] - phi[1], TWO_PI);
	double slack = slack_factor(&p->ext, beta);
	int n = fp->n_strips;
	double ds = fp->w_m / n;
	double area = ds * (1.0 - p->ext.fin_lost[side]);   /* a torn film: fault.fin_lost */
	/* strip crank angles phi1 - (k + 1/2) beta / n + phase0, stepped by rotation */
	double a0 = phi[0] - 0.5 * beta / n + p->link.phase0_rad;
	double cp = cos(a0), sp = sin(a0), cd = cos(beta / n), sd = sin(beta / n);
	v3_set(f_b, 0, 0, 0);
	v3_set(m_b, 0, 0, 0);
	q_crank[0] = q_crank[1] = 0;
	/* the imaginary group at s blends G1 and G2 linearly: crank, coupler,
	 * pivot, and the mount and bend angles, whose rotations are stepped from
	 * strip to strip like the crank angle (rot holds G1's) */
	const manta_linkage *l1 = &p->link, *l2 = &p->link2;
	double dq[4] = {(l2->crank_m - l1->crank_m) / fp->w_m, (l2->coupler_m - l1->coupler_m) / fp->w_m,
			(l2->ground_u_m - l1->ground_u_m) / fp->w_m,
			(l2->ground_w_m - l1->ground_w_m) / fp->w_m};
	double dmount = (l2->mount_rad - l1->mount_rad) / fp->w_m;
	double dbm = (l2->bias_rad + l2->mount_rad - l1->bias_rad - l1->mount_rad) / fp->w_m;
	int same = dq[0] == 0 && dq[1] == 0 && dq[2] == 0 && dq[3] == 0 && dmount == 0 && dbm == 0;
	manta_linkage_rot rk = *rot, rstep = {1, 0, 1, 0};
	if (!same) {
		/* the rotations depend on the parameters alone: both sides and
		 * every derivative of a step ask for the same ones, so the last
		 * are kept (per thread) and the values are the same bits */
		static _Thread_local struct {
			int valid;
			double key[7];
			manta_linkage_rot rk, rstep;
		} memo;
		double key[7] = {rot->cm, rot->sm, rot->cbm, rot->sbm, dmount, dbm, ds};
		if (!memo.valid || memcmp(key, memo.key, sizeof key)) {
			double h = 0.5 * ds, a = dmount * h, b = dbm * h; /* to the first strip's middle */
			double ca = cos(a), sa = sin(a), cb = cos(b), sb = sin(b);
			rk.cm = rot->cm * ca - rot->sm * sa, rk.sm = rot->sm * ca + rot->cm * sa;
			rk.cbm = rot->cbm * cb - rot->sbm * sb, rk.sbm = rot->sbm * cb + rot->cbm * sb;
			rstep = (manta_linkage_rot){cos(dmount * ds), sin(dmount * ds), cos(dbm * ds),
						    sin(dbm * ds)};
			memcpy(memo.key, key, sizeof key);
			memo.rk = rk, memo.rstep = rstep, memo.valid = 1;
		}
		rk = memo.rk, rstep = memo.rstep;
	}
	for (int k = 0; k < n; k++) {
		double w = (k + 0.5) / n, s = w * fp->w_m;
		manta_linkage lk = *l1;
		lk.crank_m += s * dq[0], lk.coupler_m += s * dq[1];
		lk.ground_u_m += s * dq[2], lk.ground_w_m += s * dq[3];
		manta_linkage_vec lp;
		double qs = 0, qi = 0;
		int rc = same ? manta_linkage_eval_cs(&lk, &rk, cp, sp, &lp)
			      : manta_linkage_eval_cs_dq(&lk, &rk, cp, sp, dq, &lp, &qs, &qi);
		qs += dmount, qi += dbm;
		double t = cp * cd + sp * sd;   /* rotate by -beta / n */
		sp = sp * cd - cp * sd, cp = t;
		double c1 = rk.cm * rstep.cm - rk.sm * rstep.sm, c2 = rk.cbm * rstep.cbm - rk.sbm * rstep.sbm;
		rk.sm = rk.sm * rstep.cm + rk.cm * rstep.sm, rk.cm = c1;
		rk.sbm = rk.sbm * rstep.cbm + rk.cbm * rstep.sbm, rk.cbm = c2;
		if (rc)   /* a linkage that cannot close (bad parameters): no film there */
			continue;
		strip_geo g;
		/* the rod angles' rates along s: through the crank angle phi(s) and
		 * through the blended lengths */
		double dphi_ds = -beta / fp->w_m;
		strip_build(fp, sy, s, &lp, lp.ds * dphi_ds + qs, lp.di * dphi_ds + qi, &g);
		double phis = (1.0 - w) * phid[0] + w * phid[1];
		double q = 0;
		for (int i = 0; i < 2; i++)
			q += element_force(p, &c, &g, i, phis, area, slack, f_b, m_b);
		q_crank[0] += (1.0 - w) * q;
		q_crank[1] += w * q;
	}
}

void manta_fin_wrench(const manta_params *p, const manta_x *x, const double psi_rad[2],
		      const double psi_radps[2], double f_b_n[3], double m_b_nm[3],
		      double q_crank_nm[MANTA_N_MOTORS])
{
	/* G1's rotations, from its parameters alone (kept per thread, as above) */
	static _Thread_local struct {
		int valid;
		double mount, bias;
		manta_linkage_rot rot;
	} memo;
	if (!memo.valid || memo.mount != p->link.mount_rad || memo.bias != p->link.bias_rad) {
		manta_linkage_prepare(&p->link, &memo.rot);
		memo.mount = p->link.mount_rad, memo.bias = p->link.bias_rad, memo.valid = 1;
	}
	manta_linkage_rot rot = memo.rot;
	v3_set(f_b_n, 0, 0, 0);
	v3_set(m_b_nm, 0, 0, 0);
	for (int side = 0; side < 2; side++) {
		double f[3], m[3];
		manta_fin_side(p, &rot, side, x, psi_rad[side], psi_radps[side], f, m,
			       &q_crank_nm[2 * side]);
		v3_axpy(f_b_n, 1.0, f, f_b_n);
		v3_axpy(m_b_nm, 1.0, m, m_b_nm);
	}
}
