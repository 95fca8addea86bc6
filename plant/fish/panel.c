/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * panel.c - 2-D unsteady Hess-Smith panel method with a free point-vortex
 * wake (Katz & Plotkin, Low-Speed Aerodynamics, ch. 11 and 13; Basu &
 * Hancock 1978 for the pressure Kutta condition).
 */
#include "fish/panel.h"

#include <errno.h>
#include <math.h>
#include <string.h>

#define TWO_PI (2.0 * M_PI)

/* ------------------------------------------------------------- geometry */

static double naca_t(double t_c, double x)
{
	return 5 * t_c *
	       (0.2969 * sqrt(x) - 0.1260 * x - 0.3516 * x * x + 0.2843 * x * x * x -
		0.1036 * x * x * x * x);
}

int panel_geom_naca(panel_geom *g, double t_c, double chord, int n, double x_pivot,
		    double hinge_frac)
{
	if (n < 8 || n > PANEL_MAX_N || n % 2 || !(t_c > 0) || !(chord > 0))
		return -EINVAL;
	memset(g, 0, sizeof *g);
	g->n = n;
	g->chord = chord;
	g->sharp_te = 1;
	for (int k = 0; k <= n; k++) {
		double x = 0.5 * (1 + cos(TWO_PI * k / n)); /* 1 -> 0 -> 1 */
		double y = naca_t(t_c, x);
		if (k == 0 || k == n)
			y = 0;
		g->x[k] = (x - x_pivot) * chord;
		g->y[k] = (k < n / 2 ? -y : y) * chord;
	}
	g->has_tail = hinge_frac > 0 && hinge_frac < 1;
	g->hinge_x = g->has_tail ? (hinge_frac - x_pivot) * chord : 1e30;
	g->hinge2_x = 1e30;
	return 0;
}

int panel_geom_hinge2(panel_geom *g, double x_pivot, double hinge_frac)
{
	double h2 = (hinge_frac - x_pivot) * g->chord;
	double te = (1 - x_pivot) * g->chord;
	if (!g->has_tail || !(h2 >= g->hinge_x + 0.08 * g->chord) || !(h2 <= te - 0.08 * g->chord))
		return -EINVAL;
	g->hinge2_x = h2;
	g->has_tail2 = 1;
	return 0;
}

int panel_geom_ellipse(panel_geom *g, double a, double b, int n)
{
	if (n < 8 || n > PANEL_MAX_N || !(a > 0) || !(b > 0))
		return -EINVAL;
	memset(g, 0, sizeof *g);
	g->n = n;
	g->chord = 2 * a;
	g->hinge_x = g->hinge2_x = 1e30;
	for (int k = 0; k <= n; k++) {
		double f = TWO_PI * (k % n) / n;
		g->x[k] = a * cos(f);
		g->y[k] = -b * sin(f);
	}
	return 0;
}

/* ---------------------------------------------------------- influences */

/* Velocity at (px, py) induced by unit-strength constant source and vortex
 * panels from node 1 to node 2 (unit tangent t, length l).  self: the point
 * is the panel's own control point, on its outer side. */
static void panel_infl(double x1, double y1, double tx, double ty, double l, double px,
		       double py, int self, double *su, double *sv, double *vu, double *vv)
{
	double nx = -ty, ny = tx;
	double dx = px - x1, dy = py - y1;
	double x = dx * tx + dy * ty, z = dx * nx + dy * ny;
	double lnr, dth;
	if (self) {
		lnr = 0;
		dth = M_PI;
	} else {
		double r1 = x * x + z * z, r2 = (x - l) * (x - l) + z * z;
		lnr = 0.5 * log(r1 / r2);
		dth = atan2(z * l, x * (x - l) + z * z);
	}
	double ul = lnr / TWO_PI, wl = dth / TWO_PI; /* source */
	*su = ul * tx + wl * nx;
	*sv = ul * ty + wl * ny;
	*vu = -wl * tx + ul * nx; /* vortex: u = -dth/2pi, w = lnr/2pi */
	*vv = -wl * ty + ul * ny;
}

/* Cored point vortex (ccw, unit strength) at (xv, yv), velocity at (px, py). */
static void vortex_vel(double xv, double yv, double px, double py, double d2, double *u,
		       double *v)
{
	double dx = px - xv, dy = py - yv;
	double k = 1.0 / (TWO_PI * (dx * dx + dy * dy + d2));
	*u = -dy * k;
	*v = dx * k;
}

/* LU with partial pivoting, in place. */
static int lu_factor(int n, double a[][PANEL_MAX_N], int *piv)
{
	for (int k = 0; k < n; k++) {
		int p = k;
		for (int i = k + 1; i < n; i++)
			if (fabs(a[i][k]) > fabs(a[p][k]))
				p = i;
		if (a[p][k] == 0)
			return -EDOM;
		piv[k] = p;
		if (p != k)
			for (int j = 0; j < n; j++) {
				double t = a[k][j];
				a[k][j] = a[p][j];
				a[p][j] = t;
			}
		double inv = 1.0 / a[k][k];
		for (int i = k + 1; i < n; i++) {
			double f = a[i][k] *= inv;
			if (f != 0)
				for (int j = k + 1; j < n; j++)
					a[i][j] -= f * a[k][j];
		}
	}
	return 0;
}

static void lu_solve(int n, double a[][PANEL_MAX_N], const int *piv, double *b)
{
	for (int k = 0; k < n; k++) {
		double t = b[piv[k]];
		b[piv[k]] = b[k];
		b[k] = t;
		for (int i = k + 1; i < n; i++)
			b[i] -= a[i][k] * b[k];
	}
	for (int i = n - 1; i >= 0; i--) {
		double s = b[i];
		for (int j = i + 1; j < n; j++)
			s -= a[i][j] * b[j];
		b[i] = s / a[i][i];
	}
}

/* Panel geometry (midpoints, tangents, lengths) from the node arrays. */
static void panel_frames(panel_sim *s)
{
	for (int i = 0; i < s->n; i++) {
		double dx = s->X[i + 1] - s->X[i], dy = s->Y[i + 1] - s->Y[i];
		double l = hypot(dx, dy);
		s->len[i] = l;
		s->tx[i] = dx / l;
		s->ty[i] = dy / l;
		s->xm[i] = 0.5 * (s->X[i] + s->X[i + 1]);
		s->ym[i] = 0.5 * (s->Y[i] + s->Y[i + 1]);
	}
}

/* Influence entries of panel j on control point i (normal and tangential to
 * panel i) for unit sources and unit vortex sheets. */
static void entry(const panel_sim *s, int i, int j, double *an, double *at, double *vn,
		  double *vt)
{
	double su, sv, vu, vv, nxi = -s->ty[i], nyi = s->tx[i];
	panel_infl(s->X[j], s->Y[j], s->tx[j], s->ty[j], s->len[j], s->xm[i], s->ym[i], i == j,
		   &su, &sv, &vu, &vv);
	*an = su * nxi + sv * nyi;
	*at = su * s->tx[i] + sv * s->ty[i];
	*vn = vu * nxi + vv * nyi;
	*vt = vu * s->tx[i] + vv * s->ty[i];
}

/* Influence matrices of the current geometry, and the LU of the normal one.
 * For a foil with a tail, entries within one rigid piece come from the cache
 * (they are invariant under a rigid motion of that piece). */
static int build_influence(panel_sim *s)
{
	int n = s->n, use = s->cached;
	s->per = 0;
	for (int i = 0; i < n; i++) {
		s->bn[i] = s->bt[i] = 0;
		s->per += s->len[i];
	}
	for (int i = 0; i < n; i++)
		for (int j = 0; j < n; j++) {
			double an, at, vn, vt;
			if (use && s->group[i] == s->group[j] && s->group[i] < 3) {
				an = s->an0[i][j], at = s->at0[i][j];
				vn = s->vn0[i][j], vt = s->vt0[i][j];
			} else {
				entry(s, i, j, &an, &at, &vn, &vt);
			}
			s->an[i][j] = an, s->at[i][j] = at;
			s->bn[i] += vn, s->bt[i] += vt;
		}
	return lu_factor(n, s->an, s->piv);
}

/* Fill the cache from the current geometry (call with the tail undeflected
 * or any pose: the cached entries are pose-invariant). */
static void fill_cache(panel_sim *s)
{
	for (int i = 0; i < s->n; i++)
		for (int j = 0; j < s->n; j++)
			entry(s, i, j, &s->an0[i][j], &s->at0[i][j], &s->vn0[i][j], &s->vt0[i][j]);
	s->cached = 1;
}

/* ------------------------------------------------------- added mass */

/* Potential at (px, py) of a unit source panel. */
static double source_phi(double x1, double y1, double tx, double ty, double l, double px,
			 double py, int self)
{
	double nx = -ty, ny = tx, dx = px - x1, dy = py - y1;
	double x = dx * tx + dy * ty, z = dx * nx + dy * ny;
	double r1 = x * x + z * z, r2 = (x - l) * (x - l) + z * z;
	double a = r1 > 0 ? 0.5 * x * log(r1) : 0, b = r2 > 0 ? 0.5 * (x - l) * log(r2) : 0;
	double dth = self ? 0 : atan2(z * l, x * (x - l) + z * z);
	return (a - b + z * dth - l) / TWO_PI;
}

int panel_added_mass(const panel_geom *g, double rho, double m[3][3])
{
	static panel_sim s; /* scratch; not re-entrant */
	memset(&s, 0, sizeof s);
	s.n = g->n;
	memcpy(s.X, g->x, sizeof g->x);
	memcpy(s.Y, g->y, sizeof g->y);
	panel_frames(&s);
	int rc = build_influence(&s);
	if (rc)
		return rc;
	double sig[3][PANEL_MAX_N];
	for (int k = 0; k < 3; k++) {
		for (int i = 0; i < s.n; i++) {
			double nx = -s.ty[i], ny = s.tx[i];
			double bc = k == 0 ? nx : k == 1 ? ny : s.xm[i] * ny - s.ym[i] * nx;
			sig[k][i] = bc; /* body normal velocity = fluid normal velocity */
		}
		lu_solve(s.n, s.an, s.piv, sig[k]);
	}
	for (int k = 0; k < 3; k++)
		for (int j = 0; j < 3; j++)
			m[j][k] = 0;
	for (int i = 0; i < s.n; i++) {
		double phi[3] = {0, 0, 0};
		for (int j = 0; j < s.n; j++) {
			double f = source_phi(s.X[j], s.Y[j], s.tx[j], s.ty[j], s.len[j], s.xm[i],
					      s.ym[i], i == j);
			for (int k = 0; k < 3; k++)
				phi[k] += sig[k][j] * f;
		}
		double nx = -s.ty[i], ny = s.tx[i];
		double nn[3] = {nx, ny, s.xm[i] * ny - s.ym[i] * nx};
		for (int j = 0; j < 3; j++)
			for (int k = 0; k < 3; k++)
				m[j][k] -= rho * phi[k] * nn[j] * s.len[i];
	}
	return 0;
}

/* ---------------------------------------------------- unsteady solver */

void panel_cfg_default(panel_cfg *c)
{
	c->u_inf = 1;
	c->rho = 1;
	c->dt = 0.02;
	c->wake_max = 256;
	c->shed_frac = 0.3;
	c->core_frac = 0.01;
	c->far_frac = 1.5;
	c->merge_near = 0;
}

/* Share of the tail rotation at body-frame x: a smooth ramp over +-4 % of
 * the chord around the hinge, so a thick foil bends instead of folding into
 * itself at large tail angles. */
static double ramp(const panel_geom *g, double x, double h)
{
	double d = 0.04 * g->chord, f = (x - (h - d)) / (2 * d);
	if (f <= 0)
		return 0;
	if (f >= 1)
		return 1;
	return f * f * (3 - 2 * f);
}

static double tail_share(const panel_geom *g, double x)
{
	return g->has_tail ? ramp(g, x, g->hinge_x) : 0;
}

static double tail2_share(const panel_geom *g, double x)
{
	return g->has_tail2 ? ramp(g, x, g->hinge2_x) : 0;
}

/* Nodes and node velocities in the stream frame for kinematics k.  A node
 * aft of the second hinge turns about it by its share of beta2, then with
 * everything aft of the first hinge about that one by its share of beta. */
static void place_nodes(panel_sim *s, const panel_kin *k)
{
	double c = cos(k->th), sn = sin(k->th), h1 = s->g.hinge_x, h2 = s->g.hinge2_x;
	for (int i = 0; i <= s->n; i++) {
		double x = s->g.x[i], y = s->g.y[i], vrx = 0, vry = 0; /* foil frame, rel. body */
		double f1 = tail_share(&s->g, x), f2 = tail2_share(&s->g, x);
		if (f2 > 0) {
			double b = f2 * k->beta2, cb = cos(b), sb = sin(b), dx = x - h2, dy = y;
			x = h2 + cb * dx - sb * dy;
			y = sb * dx + cb * dy;
			double w = f2 * k->beta2_dot;
			vrx = -w * y, vry = w * (x - h2);
		}
		if (f1 > 0) {
			double b = f1 * k->beta, cb = cos(b), sb = sin(b), dx = x - h1, dy = y;
			x = h1 + cb * dx - sb * dy;
			y = sb * dx + cb * dy;
			double w = f1 * k->beta_dot;
			double ux = cb * vrx - sb * vry, uy = sb * vrx + cb * vry; /* carried by b */
			vrx = ux - w * y, vry = uy + w * (x - h1);
		}
		double X = k->x0 + c * x - sn * y, Y = k->y0 + sn * x + c * y;
		s->X[i] = X, s->Y[i] = Y;
		double vx = k->u0 - k->om * (Y - k->y0), vy = k->v0 + k->om * (X - k->x0);
		vx += c * vrx - sn * vry, vy += sn * vrx + c * vry;
		s->VX[i] = vx, s->VY[i] = vy;
	}
	for (int i = 0; i < s->n; i++) {
		s->vmx[i] = 0.5 * (s->VX[i] + s->VX[i + 1]);
		s->vmy[i] = 0.5 * (s->VY[i] + s->VY[i + 1]);
		double xm = 0.5 * (s->g.x[i] + s->g.x[i + 1]);
		s->tail_panel[i] = s->g.has_tail && xm > s->g.hinge_x;
		s->tail2_panel[i] = s->g.has_tail2 && xm > s->g.hinge2_x;
		double a0 = tail_share(&s->g, s->g.x[i]), a1 = tail_share(&s->g, s->g.x[i + 1]);
		double b0 = tail2_share(&s->g, s->g.x[i]), b1 = tail2_share(&s->g, s->g.x[i + 1]);
		int g = 3; /* bending */
		if (a0 == 0 && a1 == 0)
			g = 0;
		else if (a0 == 1 && a1 == 1 && b0 == 0 && b1 == 0)
			g = 1;
		else if (a0 == 1 && a1 == 1 && b0 == 1 && b1 == 1)
			g = 2;
		s->group[i] = g;
	}
}

int panel_sim_init(panel_sim *s, const panel_geom *g, const panel_cfg *c)
{
	if (!s || !g || !c || g->n < 8 || g->n > PANEL_MAX_N || !(c->dt > 0) ||
	    c->wake_max < 2 || c->wake_max > PANEL_MAX_WAKE)
		return -EINVAL;
	memset(s, 0, sizeof *s);
	s->g = *g;
	s->c = *c;
	s->n = g->n;
	s->rigid = !g->has_tail;
	return 0;
}

double panel_total_circulation(const panel_sim *s)
{
	double t = s->gamma_b;
	for (int i = 0; i < s->nw; i++)
		t += s->wg[i];
	return t;
}

/* Merge the two oldest wake vortices into one at their |Gamma|-weighted
 * centroid: the total circulation is unchanged. */
/* Merge vortex k into k + 1 at their |Gamma|-weighted centroid with
 * Gamma = Gamma_k + Gamma_k+1: the total circulation is unchanged. */
static void wake_merge_at(panel_sim *s, int k)
{
	double g0 = s->wg[k], g1 = s->wg[k + 1], a0 = fabs(g0), a1 = fabs(g1);
	double w = a0 + a1 > 0 ? a0 / (a0 + a1) : 0.5;
	s->wx[k + 1] = w * s->wx[k] + (1 - w) * s->wx[k + 1];
	s->wy[k + 1] = w * s->wy[k] + (1 - w) * s->wy[k + 1];
	s->wg[k + 1] = g0 + g1;
	size_t m = (size_t)(s->nw - 1 - k);
	memmove(s->wx + k, s->wx + k + 1, sizeof(double) * m);
	memmove(s->wy + k, s->wy + k + 1, sizeof(double) * m);
	memmove(s->wg + k, s->wg + k + 1, sizeof(double) * m);
	s->nw--;
	s->merges++;
}

static void wake_merge(panel_sim *s)
{
	int best = 0;
	if (s->c.merge_near && s->nw > 2) {
		/* the consecutive pair (in shedding order) whose separation is the
		 * smallest against its distance from the body centre: far, close
		 * pairs act on the body almost as their sum does */
		double cx = s->xm[s->n / 2], cy = s->ym[s->n / 2], bc = INFINITY;
		double c0 = 0.25 * s->g.chord;
		for (int k = 0; k + 1 < s->nw - 8; k++) { /* the newest 8 are never merged */
			double d = hypot(s->wx[k + 1] - s->wx[k], s->wy[k + 1] - s->wy[k]);
			double r = hypot(0.5 * (s->wx[k] + s->wx[k + 1]) - cx,
					 0.5 * (s->wy[k] + s->wy[k + 1]) - cy);
			double cost = d / (r + c0);
			if (cost < bc)
				bc = cost, best = k;
		}
	}
	wake_merge_at(s, best);
}

/* Velocity induced by the body singularities at a wake point. */
static void body_vel(const panel_sim *s, double px, double py, double *u, double *v)
{
	double cx = s->xm[s->n / 2], cy = s->ym[s->n / 2];
	double ex = 0.5 * (s->X[0] + cx), ey = 0.5 * (s->Y[0] + cy);
	double far = s->c.far_frac * s->g.chord;
	*u = *v = 0;
	if (hypot(px - ex, py - ey) > far) {
		vortex_vel(ex, ey, px, py, 0, u, v);
		*u *= s->gamma_b, *v *= s->gamma_b;
		return;
	}
	for (int j = 0; j < s->n; j++) {
		double dx = px - s->xm[j], dy = py - s->ym[j], r2 = dx * dx + dy * dy;
		double l = s->len[j];
		if (r2 > 16 * l * l) { /* point source + vortex: error ~ (l/r)^2 / 12 */
			double k = l / (TWO_PI * r2);
			*u += k * (s->sig[j] * dx - s->gam * dy);
			*v += k * (s->sig[j] * dy + s->gam * dx);
			continue;
		}
		double su, sv, vu, vv;
		panel_infl(s->X[j], s->Y[j], s->tx[j], s->ty[j], s->len[j], px, py, 0, &su, &sv,
			   &vu, &vv);
		*u += s->sig[j] * su + s->gam * vu;
		*v += s->sig[j] * sv + s->gam * vv;
	}
}

/* A wake vortex convected into the body (a discrete-time artefact) is put
 * back just outside the nearest panel, its circulation unchanged. */
static void keep_outside(panel_sim *s, int i)
{
	double px = s->wx[i], py = s->wy[i], m = s->c.core_frac * s->g.chord;
	if (px < s->bb[0] - m || px > s->bb[1] + m || py < s->bb[2] - m || py > s->bb[3] + m)
		return;
	int inside = 0, best = 0;
	double bd = 1e300;
	for (int j = 0, k = s->n - 1; j < s->n; k = j++) {
		double xj = s->X[j], yj = s->Y[j], xk = s->X[k], yk = s->Y[k];
		if ((yj > py) != (yk > py) && px < (xk - xj) * (py - yj) / (yk - yj) + xj)
			inside = !inside;
		double d = (px - s->xm[j]) * (px - s->xm[j]) + (py - s->ym[j]) * (py - s->ym[j]);
		if (d < bd)
			bd = d, best = j;
	}
	double off = s->c.core_frac * s->g.chord;
	double nx = -s->ty[best], ny = s->tx[best];
	double dn = (px - s->xm[best]) * nx + (py - s->ym[best]) * ny;
	if (inside || dn < 0.25 * off) {
		double tpar = (px - s->xm[best]) * s->tx[best] + (py - s->ym[best]) * s->ty[best];
		s->wx[i] = s->xm[best] + tpar * s->tx[best] + off * nx;
		s->wy[i] = s->ym[best] + tpar * s->ty[best] + off * ny;
	}
}

static void convect_wake(panel_sim *s)
{
	s->bb[0] = s->bb[1] = s->X[0], s->bb[2] = s->bb[3] = s->Y[0];
	for (int j = 1; j < s->n; j++) {
		s->bb[0] = fmin(s->bb[0], s->X[j]), s->bb[1] = fmax(s->bb[1], s->X[j]);
		s->bb[2] = fmin(s->bb[2], s->Y[j]), s->bb[3] = fmax(s->bb[3], s->Y[j]);
	}
	double d2 = s->c.core_frac * s->g.chord;
	d2 *= d2;
	for (int i = 0; i < s->nw; i++) {
		double u, v;
		body_vel(s, s->wx[i], s->wy[i], &u, &v);
		s->wu[i] = s->c.u_inf + u;
		s->wv[i] = v;
	}
	for (int i = 0; i < s->nw; i++)
		for (int j = i + 1; j < s->nw; j++) {
			double u, v;
			vortex_vel(s->wx[j], s->wy[j], s->wx[i], s->wy[i], d2, &u, &v);
			s->wu[i] += s->wg[j] * u, s->wv[i] += s->wg[j] * v;
			s->wu[j] -= s->wg[i] * u, s->wv[j] -= s->wg[i] * v;
		}
	for (int i = 0; i < s->nw; i++) {
		s->wx[i] += s->c.dt * s->wu[i];
		s->wy[i] += s->c.dt * s->wv[i];
		keep_outside(s, i);
	}
}

/* Smaller-magnitude root of a x^2 + b x + c = 0 (the branch that stays
 * finite as a -> 0); the linear root if there is no real one. */
static double small_root(double a, double b, double c)
{
	double disc = b * b - 4 * a * c;
	if (fabs(a) < 1e-300 || disc < 0)
		return -c / b;
	double q = -0.5 * (b + copysign(sqrt(disc), b));
	return c / q;
}

int panel_sim_step(panel_sim *s, const panel_kin *k, panel_loads *out)
{
	int n = s->n, rc;
	double dt = s->c.dt, U = s->c.u_inf, d2 = s->c.core_frac * s->g.chord;
	d2 *= d2;
	place_nodes(s, k);
	panel_frames(s);
	/* the influence matrices: this outline's own, or those of a sim that
	 * has just been stepped with the same outline and kinematics */
	panel_sim *im = s->share ? s->share : s;
	if (s->share && (s->share->n != n || s->share->step != s->step + 1))
		return -EINVAL;
	if (!s->share && !s->rigid && !s->cached)
		fill_cache(s);
	if (!s->share && (!s->rigid || !s->factored)) {
		if ((rc = build_influence(s)))
			return rc;
		s->factored = 1;
	}
	/* kinematic + wake velocity at the control points, relative to the body */
	double vk[PANEL_MAX_N][2], a[PANEL_MAX_N], b[PANEL_MAX_N], wsn[PANEL_MAX_N],
		wst[PANEL_MAX_N], vt0[PANEL_MAX_N];
	/* new vortex behind the trailing edge, along its relative path */
	double vte_x = U - s->VX[0], vte_y = -s->VY[0];
	double bis_x = -(s->tx[0] - s->tx[n - 1]), bis_y = -(s->ty[0] - s->ty[n - 1]);
	double bl = hypot(bis_x, bis_y);
	double xs = s->X[0] + s->c.shed_frac * dt * vte_x;
	double ys = s->Y[0] + s->c.shed_frac * dt * vte_y;
	double dmin = 0.5 * (s->len[0] + s->len[n - 1]);
	if (hypot(xs - s->X[0], ys - s->Y[0]) < dmin && bl > 0) {
		xs = s->X[0] + dmin * bis_x / bl;
		ys = s->Y[0] + dmin * bis_y / bl;
	}
	double gold = s->gamma_b;
	for (int i = 0; i < n; i++) {
		double nx = -s->ty[i], ny = s->tx[i], px = s->xm[i], py = s->ym[i];
		double vx = U - s->vmx[i], vy = -s->vmy[i];
		vk[i][0] = vx, vk[i][1] = vy;
		for (int j = 0; j < s->nw; j++) {
			double u, v;
			vortex_vel(s->wx[j], s->wy[j], px, py, d2, &u, &v);
			vx += s->wg[j] * u, vy += s->wg[j] * v;
		}
		double u, v;
		vortex_vel(xs, ys, px, py, d2, &u, &v);
		wsn[i] = u * nx + v * ny;
		wst[i] = u * s->tx[i] + v * s->ty[i];
		if (!s->g.sharp_te)
			wsn[i] = wst[i] = 0;
		a[i] = -(vx * nx + vy * ny) - gold * wsn[i];
		b[i] = -(im->bn[i] - s->per * wsn[i]);
		vt0[i] = vx * s->tx[i] + vy * s->ty[i];
	}
	lu_solve(n, im->an, im->piv, a);
	lu_solve(n, im->an, im->piv, b);
	/* tangential velocity q_i = c_i + d_i gamma at the TE panels */
	double cc[2], dd[2];
	int te[2] = {0, n - 1};
	for (int e = 0; e < 2; e++) {
		int i = te[e];
		double c1 = vt0[i] + gold * wst[i], d1 = im->bt[i] - s->per * wst[i];
		for (int j = 0; j < n; j++)
			c1 += im->at[i][j] * a[j], d1 += im->at[i][j] * b[j];
		cc[e] = c1, dd[e] = d1;
	}
	double gam = 0;
	if (s->g.sharp_te) {
		/* Eq. (4): q1^2 - qN^2 = |Vk1|^2 - |VkN|^2 - 2 dGamma_b/dt */
		double dvk = vk[0][0] * vk[0][0] + vk[0][1] * vk[0][1] -
			     vk[n - 1][0] * vk[n - 1][0] - vk[n - 1][1] * vk[n - 1][1];
		double qa = dd[0] * dd[0] - dd[1] * dd[1];
		double qb = 2 * (cc[0] * dd[0] - cc[1] * dd[1]) + 2 * s->per / dt;
		double qc = cc[0] * cc[0] - cc[1] * cc[1] - dvk - 2 * gold / dt;
		gam = small_root(qa, qb, qc);
	}
	s->gam = gam;
	s->gamma_b = gam * s->per;
	double gshed = gold - s->gamma_b;
	for (int i = 0; i < n; i++)
		s->sig[i] = a[i] + gam * b[i];
	/* surface velocity, potential by integration along the surface, Bernoulli */
	double qt[PANEL_MAX_N];
	for (int i = 0; i < n; i++) {
		double q = vt0[i] + gold * wst[i] + gam * (im->bt[i] - s->per * wst[i]);
		for (int j = 0; j < n; j++)
			q += im->at[i][j] * s->sig[j];
		qt[i] = q;
	}
	double phi = 0;
	for (int i = 0; i < n; i++) {
		double pt = qt[i] - (vk[i][0] * s->tx[i] + vk[i][1] * s->ty[i]);
		if (i > 0) {
			double ptp = qt[i - 1] -
				     (vk[i - 1][0] * s->tx[i - 1] + vk[i - 1][1] * s->ty[i - 1]);
			phi += 0.5 * (pt + ptp) * hypot(s->xm[i] - s->xm[i - 1], s->ym[i] - s->ym[i - 1]);
		}
		s->phi[i] = phi;
	}
	double fx = 0, fy = 0, mz = 0, mzb = 0, rho = s->c.rho;
	for (int i = 0; i < n; i++) {
		double dphi = (s->phi[i] - s->phi_prev[i]) / dt;
		double vk2 = vk[i][0] * vk[i][0] + vk[i][1] * vk[i][1];
		double p = rho * (0.5 * vk2 - 0.5 * qt[i] * qt[i] - dphi);
		s->cp[i] = U > 0 ? p / (0.5 * rho * U * U) : p;
		double nx = -s->ty[i], ny = s->tx[i];
		double fxi = -p * s->len[i] * nx, fyi = -p * s->len[i] * ny;
		double m = (s->xm[i] - k->x0) * fyi - (s->ym[i] - k->y0) * fxi;
		fx += fxi, fy += fyi, mz += m;
		if (!s->tail_panel[i])
			mzb += m;
		s->phi_prev[i] = s->phi[i];
	}
	/* shed, bound the wake, convect */
	if (s->g.sharp_te) {
		if (s->nw >= s->c.wake_max)
			wake_merge(s);
		s->wx[s->nw] = xs, s->wy[s->nw] = ys, s->wg[s->nw] = gshed;
		s->nw++;
	}
	panel_loads *L = &s->last;
	L->t = s->step * dt;
	L->fx = fx, L->fy = fy, L->mz = mz, L->mz_body = mzb;
	double q = 0.5 * rho * U * U * s->g.chord;
	L->cl = q > 0 ? fy / q : 0;
	L->cd = q > 0 ? fx / q : 0;
	L->cm = q > 0 ? mz / (q * s->g.chord) : 0;
	L->gamma_b = s->gamma_b;
	L->gamma_shed = gshed;
	convect_wake(s);
	double gw = 0;
	for (int i = 0; i < s->nw; i++)
		gw += s->wg[i];
	L->gamma_wake = gw;
	s->step++;
	if (out)
		*out = *L;
	return 0;
}

/* Steady Hess-Smith: no wake, Kutta as equal TE tangential speeds. */
int panel_steady(const panel_geom *g, double alpha_rad, double *cl, double *cm)
{
	static panel_sim s; /* scratch; not re-entrant */
	memset(&s, 0, sizeof s);
	s.n = g->n;
	s.g = *g;
	memcpy(s.X, g->x, sizeof g->x);
	memcpy(s.Y, g->y, sizeof g->y);
	panel_frames(&s);
	int rc = build_influence(&s), n = s.n;
	if (rc)
		return rc;
	double ux = cos(alpha_rad), uy = sin(alpha_rad), a[PANEL_MAX_N], b[PANEL_MAX_N];
	for (int i = 0; i < n; i++) {
		double nx = -s.ty[i], ny = s.tx[i];
		a[i] = -(ux * nx + uy * ny);
		b[i] = -s.bn[i];
	}
	lu_solve(n, s.an, s.piv, a);
	lu_solve(n, s.an, s.piv, b);
	double c0 = 0, d0 = 0, cN = 0, dN = 0;
	for (int j = 0; j < n; j++) {
		c0 += s.at[0][j] * a[j], d0 += s.at[0][j] * b[j];
		cN += s.at[n - 1][j] * a[j], dN += s.at[n - 1][j] * b[j];
	}
	c0 += ux * s.tx[0] + uy * s.ty[0], d0 += s.bt[0];
	cN += ux * s.tx[n - 1] + uy * s.ty[n - 1], dN += s.bt[n - 1];
	double gam = -(c0 + cN) / (d0 + dN); /* q1 = -qN */
	double fx = 0, fy = 0, mz = 0;
	for (int i = 0; i < n; i++) {
		double q = ux * s.tx[i] + uy * s.ty[i] + gam * s.bt[i];
		for (int j = 0; j < n; j++)
			q += s.at[i][j] * (a[j] + gam * b[j]);
		double cpi = 1 - q * q, nx = -s.ty[i], ny = s.tx[i];
		double fxi = -cpi * s.len[i] * nx, fyi = -cpi * s.len[i] * ny;
		fx += fxi, fy += fyi;
		mz += s.xm[i] * fyi - s.ym[i] * fxi;
	}
	double c = g->chord;
	/* lift normal to the stream, moment nose-up positive (= clockwise) */
	*cl = (-fx * uy + fy * ux) / c; /* forces from Cp are already over 1/2 rho U^2 */
	*cm = -mz / (c * c);
	return 0;
}

/* ------------------------------------------------------------ motions */

void panel_motion_kin(const panel_motion *m, double t, panel_kin *k)
{
	double w = m->omega, sw = sin(w * t), cw = cos(w * t);
	memset(k, 0, sizeof *k);
	switch (m->kind) {
	case PANEL_HEAVE:
		k->y0 = m->h0 * sw;
		k->v0 = m->h0 * w * cw;
		k->th = -m->alpha_m;
		break;
	case PANEL_PITCH:
		/* nose-up alpha is a clockwise rotation of the foil */
		k->th = -(m->alpha_m + m->a0 * sw);
		k->om = -m->a0 * w * cw;
		break;
	case PANEL_IMPULSIVE:
		k->th = -m->alpha_m;
		break;
	case PANEL_BODYTAIL:
		k->th = m->a0 * sw;
		k->om = m->a0 * w * cw;
		k->beta = m->tail_amp * sin(w * t - m->tail_lag);
		k->beta_dot = m->tail_amp * w * cos(w * t - m->tail_lag);
		break;
	}
}

const char *const panel_lag_reading_name[PANEL_LAG_READINGS] = {"lag", "lead", "abs-lag",
								  "abs-lead"};

double panel_rel_lag(panel_lag_reading r, double a0, double tail_amp, double lag)
{
	double sg = (r == PANEL_LEAD_REL || r == PANEL_LEAD_ABS) ? -1 : 1;
	if (r == PANEL_LAG_REL || r == PANEL_LEAD_REL)
		return sg * lag;
	/* absolute tail angle P e^{-i sg lag}; beta = P e^{-i sg lag} - a0 with
	 * |beta| = tail_amp: P^2 - 2 a0 P cos(lag) + a0^2 - tail_amp^2 = 0, the
	 * larger root (P > 0 for tail_amp >= a0) */
	double s = a0 * sin(lag), d = tail_amp * tail_amp - s * s;
	double P = a0 * cos(lag) + sqrt(d > 0 ? d : 0);
	double br = P * cos(lag) - a0, bi = -sg * P * sin(lag);
	return -atan2(bi, br);
}

int panel_bodytail_apm(panel_sim *s, double tail_amp_rad, double lag_rad, int n_panels,
		       int steps_per_period, panel_apm_result *r)
{
	return panel_bodytail_apm_ex(s, tail_amp_rad, lag_rad, n_panels, steps_per_period, NAN, NAN,
				     NAN, r);
}

int panel_bodytail_apm_ex(panel_sim *s, double tail_amp_rad, double lag_rad, int n_panels,
			  int steps_per_period, double core_frac, double shed_frac,
			  double pivot, panel_apm_result *r)
{
	panel_geom g;
	panel_cfg c;
	int rigid = tail_amp_rad == 0, rc;
	if ((rc = panel_geom_naca(&g, 0.30, 1, n_panels, isnan(pivot) ? 0.3 : pivot,
				  rigid ? 0 : 0.75)))
		return rc;
	panel_cfg_default(&c);
	c.u_inf = 0.5;
	c.dt = 1.0 / steps_per_period; /* period 1 s at w = 2 pi */
	c.wake_max = 3 * steps_per_period;
	c.core_frac = isnan(core_frac) ? 0.05 : core_frac;
	if (!isnan(shed_frac))
		c.shed_frac = shed_frac;
	if (c.wake_max > PANEL_MAX_WAKE)
		c.wake_max = PANEL_MAX_WAKE;
	if ((rc = panel_sim_init(s, &g, &c)))
		return rc;
	panel_motion m = {PANEL_BODYTAIL, 2 * M_PI, 0, 15 * M_PI / 180, 0, tail_amp_rad, lag_rad};
	double ip = 0, ia = 0, mp = 0, na = 0, nt = 0;
	for (int i = 0; i < 3 * steps_per_period; i++) {
		panel_kin k;
		panel_loads L;
		panel_motion_kin(&m, i * c.dt, &k);
		if ((rc = panel_sim_step(s, &k, &L)))
			return rc;
		if (i < steps_per_period)
			continue;
		double M = L.mz;
		if (k.om * M >= 0)
			ip += fabs(M);
		ia += fabs(M);
		if (fabs(M) > mp)
			mp = fabs(M);
		/* a shed vortex of the sign of Omega_b assists (Fig. 11) */
		if (k.om * L.gamma_shed > 0)
			na++;
		nt++;
	}
	r->apm = ia > 0 ? ip / ia : 0;
	r->m_peak = mp;
	r->shed_assist = nt > 0 ? na / nt : 0;
	return 0;
}

/* --------------------------------------------------------- analytic */

void panel_theodorsen_c(double k, double *f, double *g)
{
	/* C = H1/(H1 + i H0), H = J - i Y (Hankel functions of the second kind) */
	double j0v = j0(k), j1v = j1(k), y0v = y0(k), y1v = y1(k);
	double h1r = j1v, h1i = -y1v, h0r = j0v, h0i = -y0v;
	double dr = h1r - h0i, di = h1i + h0r; /* H1 + i H0 */
	double den = dr * dr + di * di;
	*f = (h1r * dr + h1i * di) / den;
	*g = (h1i * dr - h1r * di) / den;
}

void panel_theodorsen_cl(double k, double a, int pitch, double *re, double *im)
{
	/* L = pi rho b^2 (-y'' + U al' - b a al'') + 2 pi rho U b C (-y' + U al + b(1/2 - a) al'),
	 * CL = L / (rho U^2 b); with U = b = 1, w = k; y = h e^{iwt}, al = a0 e^{iwt}. */
	double F, G;
	panel_theodorsen_c(k, &F, &G);
	double nr, ni, qr, qi; /* noncirculatory and quasi-steady parts */
	if (!pitch) {        /* per unit h/b */
		nr = k * k, ni = 0;          /* -y'' = k^2 h */
		qr = 0, qi = -k;             /* -y' = -i k h */
	} else {             /* per unit alpha */
		nr = a * k * k, ni = k;      /* U al' - b a al'' = i k + a k^2 */
		qr = 1, qi = (0.5 - a) * k;  /* U al + b (1/2 - a) al' */
	}
	/* CL = pi (n) + 2 pi C q */
	*re = M_PI * nr + 2 * M_PI * (F * qr - G * qi);
	*im = M_PI * ni + 2 * M_PI * (F * qi + G * qr);
}

double panel_wagner_jones(double s)
{
	return 1 - 0.165 * exp(-0.0455 * s) - 0.335 * exp(-0.3 * s);
}
