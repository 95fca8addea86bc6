/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * fish.c - reduced-order plant of the momentum-wheel fish robots A-D.
 *
 * Pipeline of one step (RK4): motor drive -> link kinematics (Jacobians) ->
 * mass matrix with added mass -> hydrodynamic generalised forces (drag,
 * shedding with memory, reactive thrust) -> momentum rates -> hinge stops.
 */
#include "fish/fish.h"

#include <errno.h>
#include <math.h>
#include <string.h>
#include <strings.h>

#define DEG (M_PI / 180.0)
#define NL (1 + FISH_MAX_SEG) /* links: body + segments */

enum { QX = 0, QY, QTH, QB1, QB2, QPSI };

/* ---------------------------------------------------------------- params */

/* Per-hinge stop that gives the assembly's degree of rotation when every
 * hinge of the chain sits at the same stop (bisection on the TE angle). */
static double assembly_angle(const fish_params *p, double b)
{
	double x = 0, y = 0, a = 0;
	for (int i = 0; i < p->n_seg; i++) {
		a += b;
		x += p->seg[i].len_m * cos(a);
		y += p->seg[i].len_m * sin(a);
	}
	return atan2(y, x);
}

static void split_tail_stop(fish_params *p)
{
	double lo = 0, hi = M_PI / 2;
	for (int it = 0; it < 60; it++) {
		double mid = 0.5 * (lo + hi);
		if (assembly_angle(p, mid) < p->tail_rot_max_rad)
			lo = mid;
		else
			hi = mid;
	}
	for (int i = 0; i < p->n_seg; i++)
		p->seg[i].beta_max_rad = 0.5 * (lo + hi);
}

/* A thin plate of depth h0 -> h1 over len, density of printed plastic. */
static void seg_plate(fish_seg *s, double len, double h0, double h1, double mass)
{
	s->len_m = len;
	s->h_root_m = h0;
	s->h_tip_m = h1;
	s->mass_kg = mass;
	/* centroid and inertia of a trapezoidal plate about its root */
	double a = h0, b = h1 - h0; /* h(s) = a + b s/len */
	double m0 = len * (a + b / 2), m1 = len * len * (a / 2 + b / 3);
	double m2 = len * len * len * (a / 3 + b / 4);
	s->xc_m = m1 / m0;
	s->j_root_kgm2 = mass * m2 / m0;
}

void fish_params_default(fish_params *p, fish_robot r)
{
	static const char *names[] = {"A", "B", "C", "D"};
	static const double mass[] = {1.190, 1.160, 1.160, 1.150};
	static const double ltot[] = {0.365, 0.365, 0.375, 0.375};
	static const double rot[] = {0, 27, 50, 80};
	memset(p, 0, sizeof *p);
	p->robot = r;
	p->name = names[r];
	p->mass_total_kg = mass[r];
	p->length_total_m = ltot[r];
	p->body_width_m = 0.14;
	p->x_nose_m = 0.11; /* rotor at the thickest section, 30 % chord */
	p->rotor_mass_kg = 0.41;
	p->rotor_j_kgm2 = 14.661e-4;
	p->rotor_max_radps = 825 * DEG;
	p->motor_vbat_v = 7.4;
	p->motor_r_ohm = 30;
	p->rotor_fric_nms = 2e-5;
	p->speed_kp = 0.5;
	p->hinge_damp_nms = 9.559e-6;
	p->restitution = 0.2;
	p->fluid_on = 1;
	p->rho_kgm3 = 1000;
	/* Calibrated (MODEL.md) to the paper's turns from rest, from 10 cm/s and
	 * with bursts and to the tail phase while swimming, shared by all four
	 * robots: body draft and drag, shedding, thrust, wake memory, the fluid
	 * the body's yaw entrains; the tail plate depths the paper does not give
	 * (B, C's first segment) and the tail masses (`hil reproduce fish --fit`). */
	p->body_h_m = 0.022361;
	p->cd_normal_body = 3.7387;
	p->cd_normal_tail = 0.54289;
	p->cd_axial = 0.45617;
	p->cf_skin = 0.01;
	p->am_axial_frac = 0.08;
	p->shed_gain = 1.0577;
	p->shed_speed_gain = 0.742;
	p->thrust_gain = 0.42459;
	p->spin_tau_s = 4.223;
	p->spin_entrain = 0.41813;
	p->panel_span_m = 0.0319;
	p->panel_n = 64;
	p->panel_wake_max = 128;
	p->panel_dt_s = 0.005; /* 2.5 ms changes the turns by < 0.5 % (MODEL.md) */
	p->tail_rot_max_rad = rot[r] * DEG;
	/* tail masses: plates of printed plastic (B 30 g, C 12 + 8 g, D 18 + 8 g)
	 * with a gyro each; the fit made them 2.5 times that (MODEL.md, "Calibration") */
	const double ms = 2.5472;
	switch (r) {
	case FISH_A:
		p->n_seg = 0;
		p->body_len_m = 0.365;
		break;
	case FISH_B:
		p->n_seg = 1;
		p->body_len_m = 0.265;
		seg_plate(&p->seg[0], 0.10, 0.0092547, 0.0092547, 0.030 * ms); /* depth calibrated */
		break;
	case FISH_C:
		p->n_seg = 2;
		p->body_len_m = 0.27;
		seg_plate(&p->seg[0], 0.045, 0.024, 0.024, 0.012 * ms); /* depth calibrated (the swim-up) */
		seg_plate(&p->seg[1], 0.06, 0.02, 0.0, 0.008 * ms);
		break;
	default:
		p->n_seg = 2;
		p->body_len_m = 0.27;
		seg_plate(&p->seg[0], 0.045, 0.045, 0.025, 0.018 * ms); /* trapezoid 4.5 -> 2.5 cm */
		seg_plate(&p->seg[1], 0.06, 0.02, 0.0, 0.008 * ms);
		break;
	}
	double mt = 0;
	for (int i = 0; i < p->n_seg; i++)
		mt += p->seg[i].mass_kg;
	p->body_mass_kg = p->mass_total_kg - p->rotor_mass_kg - mt;
	/* solid ellipse of the body planform about the rotor centre */
	double a = 0.5 * 0.365, b = 0.5 * p->body_width_m;
	p->body_xc_m = p->x_nose_m - a;
	p->body_j_kgm2 = p->body_mass_kg * ((a * a + b * b) / 4 + p->body_xc_m * p->body_xc_m);
	/* the robot's mass lies more in its middle (motor, wheel, batteries)
	 * than a solid planform's: the fit's figure (MODEL.md, "Calibration") */
	p->body_j_kgm2 *= 0.7481;
	split_tail_stop(p);
	/* wheel constants: full duty gives rotor_max against the bearing friction */
	double w = p->rotor_max_radps, V = p->motor_vbat_v, R = p->motor_r_ohm;
	double disc = V * V - 4 * w * w * p->rotor_fric_nms * R;
	p->motor_ke_vs = (V + sqrt(disc > 0 ? disc : 0)) / (2 * w);
	p->ext.tail_free = 1;
	p->ext.wake_tau_s = 2.8407;
	p->ext.wake_entrain = 0.95128;
	p->ext.added_mass_scale = 1;
	p->ext.rotor_err_frac = 0;
}

int fish_robot_from_name(const char *s)
{
	if (!s || !s[0] || s[1])
		return -1;
	int c = s[0] | 0x20;
	return (c >= 'a' && c <= 'd') ? c - 'a' : -1;
}

/* ------------------------------------------------------------ extensions */

static const plant_ext_param ext_tail[] = {
	{"free", "1", 0, 0, 1, 0, 0, 0},
};
static const plant_ext_param ext_wake[] = {
	/* not smooth at 0: off there, instantaneous just above; a near wake
	 * relaxes over seconds (the plant's own 3.2 s), never within 0.1 s */
	{"tau_s", "s", 0, 0, 10, 0, 0.1, 10},
	{"entrain", "1", 0, 0, 1, 1, 0, 0},
};
static const plant_ext_param ext_am[] = {
	{"scale", "1", 0, 0, 2, 1, 0, 0},
};
static const plant_ext_param ext_rotor[] = {
	{"frac", "1", 0, -0.07, 0.01, 1, 0, 0},
};
static const plant_ext_param ext_gyro[] = {
	{"body_radps", "rad/s", 0, -0.05, 0.05, 1, 0, 0},
	{"tail_radps", "rad/s", 0, -0.05, 0.05, 1, 0, 0},
};
static const plant_ext_param ext_noise[] = {
	{"sd_radps", "rad/s", 0, 0, 0.05, 1, 0, 0},
};

static const plant_ext_desc fish_ext_table[] = {
	{"passive_tail", "unsprung tail hinges free within their stops (0: tail locked, a rigid foil)",
	 1, ext_tail, 0},
	{"wake_memory", "near-wake fluid entrained by the shed vorticity, relaxing with tau (0: fluid at rest)",
	 2, ext_wake, 0},
	{"added_mass", "strip-theory added mass of body and tail segments in the kinetic energy",
	 1, ext_am, 0},
	{"rotor_speed_error", "wheel speed differs from the command by a fraction (770-830 deg/s)",
	 1, ext_rotor, 0},
	{"gyro_bias", "constant bias of the body and tail-segment gyros", 2, ext_gyro, 0},
	{"gyro_noise", "white noise on every gyro sample, seeded", 1, ext_noise, 1},
};

const plant_ext_desc *fish_extensions(size_t *n)
{
	*n = sizeof fish_ext_table / sizeof fish_ext_table[0];
	return fish_ext_table;
}

static double *ext_slot(fish_ext *e, const char *ext, const char *param)
{
	static const struct {
		const char *ext, *param;
		size_t off;
	} map[] = {
		{"passive_tail", "free", offsetof(fish_ext, tail_free)},
		{"wake_memory", "tau_s", offsetof(fish_ext, wake_tau_s)},
		{"wake_memory", "entrain", offsetof(fish_ext, wake_entrain)},
		{"added_mass", "scale", offsetof(fish_ext, added_mass_scale)},
		{"rotor_speed_error", "frac", offsetof(fish_ext, rotor_err_frac)},
		{"gyro_bias", "body_radps", offsetof(fish_ext, gyro_bias_body_radps)},
		{"gyro_bias", "tail_radps", offsetof(fish_ext, gyro_bias_tail_radps)},
		{"gyro_noise", "sd_radps", offsetof(fish_ext, gyro_noise_radps)},
		{"sensor", "i_noise_a", offsetof(fish_ext, i_noise_a)},
		{"sensor", "ar1", offsetof(fish_ext, noise_ar1)},
		{"disturbance", "yaw_Nm", offsetof(fish_ext, dist_yaw_nm)},
		{"disturbance", "hinge_k_Nm_per_rad", offsetof(fish_ext, dist_hinge_k)},
		{"fault", "hinge_stuck.tail1", offsetof(fish_ext, hinge_stuck[0])},
		{"fault", "hinge_stuck.tail2", offsetof(fish_ext, hinge_stuck[1])},
		{"fault", "hinge_broken.tail1", offsetof(fish_ext, hinge_broken[0])},
		{"fault", "hinge_broken.tail2", offsetof(fish_ext, hinge_broken[1])},
		{"fault", "wheel_locked", offsetof(fish_ext, wheel_locked)},
		{"fault", "bearing.viscous_nms", offsetof(fish_ext, bearing_visc_nms)},
		{"fault", "bearing.coulomb_nm", offsetof(fish_ext, bearing_coul_nm)},
		{"fault", "current.n_mps", offsetof(fish_ext, current_mps[0])},
		{"fault", "current.e_mps", offsetof(fish_ext, current_mps[1])},
		{"fault", "current.d_mps", offsetof(fish_ext, current_mps[2])},
	};
	for (size_t i = 0; i < sizeof map / sizeof map[0]; i++)
		if (!strcmp(map[i].ext, ext) && !strcmp(map[i].param, param))
			return (double *)((char *)e + map[i].off);
	return NULL;
}

static const plant_ext_param *ext_param(const char *ext, const char *param)
{
	size_t n;
	const plant_ext_desc *t = fish_extensions(&n);
	for (size_t i = 0; i < n; i++)
		for (size_t k = 0; k < t[i].n_params; k++)
			if (!strcmp(t[i].name, ext) && !strcmp(t[i].params[k].name, param))
				return &t[i].params[k];
	return NULL;
}

int fish_ext_set(fish_params *p, const char *ext, const char *param, double v)
{
	double *d = ext_slot(&p->ext, ext, param);
	const plant_ext_param *e = ext_param(ext, param);
	if (!d)
		return -ENOENT;
	if (e ? !(v >= e->lo && v <= e->hi)
	      : !strcmp(ext, "sensor") && !(v >= 0 && (strcmp(param, "ar1") || v < 1)))
		return -ERANGE;
	if (!e && !isfinite(v))
		return -ERANGE;
	if (!strcmp(ext, "fault") && !(strncmp(param, "current.", 8) ? v >= 0 && v <= 1 : v >= -5 && v <= 5))
		return -ERANGE;   /* flags and frictions 0..1, a current to 5 m/s */
	*d = v;
	return 0;
}

int fish_ext_get(const fish_params *p, const char *ext, const char *param, double *v)
{
	double *d = ext_slot((fish_ext *)&p->ext, ext, param);
	if (!d)
		return -ENOENT;
	*v = *d;
	return 0;
}

void fish_ext_neutral(fish_params *p)
{
	size_t n;
	const plant_ext_desc *t = fish_extensions(&n);
	for (size_t i = 0; i < n; i++)
		for (size_t k = 0; k < t[i].n_params; k++)
			fish_ext_set(p, t[i].name, t[i].params[k].name, t[i].params[k].neutral);
}

/* ------------------------------------------------------------ kinematics */

/* Velocity Jacobian of one link at its origin, in its own frame:
 * (u, w, omega) = J * qdot, plus its geometry. */
typedef struct link {
	double ju[FISH_NQ], jw[FISH_NQ], jo[FISH_NQ];
	double x0, x1;   /* local x extent (aft end x0 < x1) */
	double h0, h1;   /* depth at x1 end (fore) and x0 end (aft) */
	double g[3][3];  /* inertia in (u, w, omega) incl. added mass */
	double cdn;      /* normal drag coefficient */
} link;

static int n_links(const fish_params *p)
{
	return 1 + p->n_seg;
}

/* Depth of a link at local x, linear between the fore and aft ends. */
static double link_h(const link *l, double x)
{
	double f = (l->x1 - x) / (l->x1 - l->x0);
	return l->h0 + (l->h1 - l->h0) * f;
}

static const double gl_x[3] = {-0.7745966692414834, 0.0, 0.7745966692414834};
static const double gl_w[3] = {0.5555555555555556, 0.8888888888888888, 0.5555555555555556};

/* Added-mass moments A0, A1, A2 of the lateral strip mass rho pi h^2 / 2. */
static void strip_moments(const fish_params *p, const link *l, double a[3])
{
	double half = 0.5 * (l->x1 - l->x0), mid = 0.5 * (l->x1 + l->x0);
	double k = p->ext.added_mass_scale * p->rho_kgm3 * M_PI / 2 * (p->fluid_on ? 1 : 0);
	a[0] = a[1] = a[2] = 0;
	for (int i = 0; i < 3; i++) {
		double x = mid + half * gl_x[i], h = link_h(l, x);
		double m = k * h * h * half * gl_w[i];
		a[0] += m;
		a[1] += m * x;
		a[2] += m * x * x;
	}
}

static void build_links(const fish_params *p, const double *q, link *L)
{
	double c = cos(q[QTH]), s = sin(q[QTH]);
	link *b = &L[0];
	memset(L, 0, sizeof(link) * NL);
	b->ju[QX] = c, b->ju[QY] = s;
	b->jw[QX] = -s, b->jw[QY] = c;
	b->jo[QTH] = 1;
	b->x1 = p->x_nose_m;
	b->x0 = p->x_nose_m - p->body_len_m;
	b->h0 = b->h1 = p->body_h_m;
	b->cdn = p->cd_normal_body;
	double m = p->body_mass_kg + p->rotor_mass_kg, xc = p->body_xc_m * p->body_mass_kg / m;
	double jo = p->body_j_kgm2;
	for (int k = 0; k <= p->n_seg; k++) {
		link *l = &L[k];
		if (k > 0) {
			const link *a = &L[k - 1];
			const fish_seg *sg = &p->seg[k - 1];
			double cb = cos(q[QB1 + k - 1]), sb = sin(q[QB1 + k - 1]);
			for (int j = 0; j < FISH_NQ; j++) {
				double uh = a->ju[j], wh = a->jw[j] + a->x0 * a->jo[j];
				l->ju[j] = cb * uh + sb * wh;
				l->jw[j] = -sb * uh + cb * wh;
				l->jo[j] = a->jo[j];
			}
			l->jo[QB1 + k - 1] += 1;
			l->x1 = 0;
			l->x0 = -sg->len_m;
			l->h0 = sg->h_root_m;
			l->h1 = sg->h_tip_m;
			l->cdn = p->cd_normal_tail;
			m = sg->mass_kg;
			xc = -sg->xc_m;
			jo = sg->j_root_kgm2;
		}
		double am[3];
		strip_moments(p, l, am);
		double a11 = k == 0 ? p->am_axial_frac * am[0] : 0;
		l->g[0][0] = m + a11;
		l->g[1][1] = m + am[0];
		l->g[1][2] = l->g[2][1] = m * xc + am[1];
		l->g[2][2] = jo + am[2];
	}
}

/* Which coordinates are free: hinges of existing, unlocked segments. */
static int dof_free(const fish_params *p, int j)
{
	if (j == QB1 || j == QB2)
		return (j - QB1) < p->n_seg && p->ext.tail_free >= 0.5 && p->ext.hinge_stuck[j - QB1] < 0.5;
	if (j == QPSI)
		return p->ext.wheel_locked < 0.5;
	return 1;
}

static void mass_matrix(const fish_params *p, const link *L, double M[FISH_NQ][FISH_NQ])
{
	memset(M, 0, sizeof(double) * FISH_NQ * FISH_NQ);
	for (int k = 0; k < n_links(p); k++) {
		const link *l = &L[k];
		const double *J[3] = {l->ju, l->jw, l->jo};
		for (int a = 0; a < 3; a++)
			for (int b = 0; b < 3; b++) {
				double g = l->g[a][b];
				if (g == 0)
					continue;
				for (int i = 0; i < FISH_NQ; i++) {
					double gi = g * J[a][i];
					if (gi == 0)
						continue;
					for (int j = 0; j < FISH_NQ; j++)
						M[i][j] += gi * J[b][j];
				}
			}
	}
	double ir = p->rotor_j_kgm2;
	M[QTH][QTH] += ir, M[QPSI][QPSI] += ir;
	M[QTH][QPSI] += ir, M[QPSI][QTH] += ir;
	for (int j = 0; j < FISH_NQ; j++)
		if (!dof_free(p, j)) {
			for (int i = 0; i < FISH_NQ; i++)
				M[i][j] = M[j][i] = 0;
			M[j][j] = 1;
		}
}

/* Solve M x = b by Cholesky (M symmetric positive definite, 6x6). */
static int chol_solve(double M[FISH_NQ][FISH_NQ], const double *b, double *x)
{
	double Lm[FISH_NQ][FISH_NQ] = {{0}};
	for (int i = 0; i < FISH_NQ; i++)
		for (int j = 0; j <= i; j++) {
			double s = M[i][j];
			for (int k = 0; k < j; k++)
				s -= Lm[i][k] * Lm[j][k];
			if (i == j) {
				if (s <= 0)
					return -EDOM;
				Lm[i][i] = sqrt(s);
			} else {
				Lm[i][j] = s / Lm[j][j];
			}
		}
	double y[FISH_NQ];
	for (int i = 0; i < FISH_NQ; i++) {
		double s = b[i];
		for (int k = 0; k < i; k++)
			s -= Lm[i][k] * y[k];
		y[i] = s / Lm[i][i];
	}
	for (int i = FISH_NQ - 1; i >= 0; i--) {
		double s = y[i];
		for (int k = i + 1; k < FISH_NQ; k++)
			s -= Lm[k][i] * x[k];
		x[i] = s / Lm[i][i];
	}
	return 0;
}

/* Conjugate momenta from the state momenta (L about the origin -> about the
 * rotor centre for the theta row), masked for locked coordinates. */
static void conj_mom(const fish_params *p, const double *q, const double *mom, double *pc)
{
	for (int j = 0; j < FISH_NQ; j++)
		pc[j] = dof_free(p, j) ? mom[j] : 0;
	pc[QTH] = mom[QTH] - q[QX] * mom[QY] + q[QY] * mom[QX];
}

static int velocities(const fish_params *p, const double *q, const double *mom, link *L,
		      double *qd)
{
	double M[FISH_NQ][FISH_NQ], pc[FISH_NQ];
	build_links(p, q, L);
	mass_matrix(p, L, M);
	conj_mom(p, q, mom, pc);
	return chol_solve(M, pc, qd);
}

static double kinetic(const fish_params *p, const link *L, const double *qd)
{
	double t = 0;
	for (int k = 0; k < n_links(p); k++) {
		const link *l = &L[k];
		double v[3] = {0, 0, 0};
		for (int j = 0; j < FISH_NQ; j++)
			v[0] += l->ju[j] * qd[j], v[1] += l->jw[j] * qd[j], v[2] += l->jo[j] * qd[j];
		for (int a = 0; a < 3; a++)
			for (int b = 0; b < 3; b++)
				t += 0.5 * l->g[a][b] * v[a] * v[b];
	}
	double wr = qd[QTH] + qd[QPSI];
	return t + 0.5 * p->rotor_j_kgm2 * wr * wr;
}

/* ------------------------------------------------------------- forces */

static double dot6(const double *a, const double *b)
{
	double s = 0;
	for (int j = 0; j < FISH_NQ; j++)
		s += a[j] * b[j];
	return s;
}

/* Add a force (fu, fw) applied at local x of link l to the generalised forces. */
static void add_force(const link *l, double x, double fu, double fw, double *Q)
{
	for (int j = 0; j < FISH_NQ; j++)
		Q[j] += fu * l->ju[j] + fw * (l->jw[j] + x * l->jo[j]);
}

typedef struct te_kin {
	double u, w;   /* TE velocity relative to still water in the last link frame */
	double h, c;   /* mean depth and chord of the shedding link */
	const link *l;
	double x;
} te_kin;

static void te_velocity(const fish_params *p, const link *L, const double *qd, te_kin *te)
{
	const link *l = &L[p->n_seg];
	double u = dot6(l->ju, qd), w = dot6(l->jw, qd), om = dot6(l->jo, qd);
	te->l = l;
	te->x = l->x0;
	te->u = u;
	te->w = w + om * l->x0;
	te->h = 0.5 * (l->h0 + l->h1);
	/* the bound circulation that the Kutta condition sets spans the whole foil */
	te->c = p->length_total_m;
}

/* Shedding force normal to the last link at its TE: the vorticity shed to
 * satisfy the Kutta condition grows with the TE velocity relative to the near
 * wake (wv: the lateral fluid velocity that earlier shedding left there). */
static double shed_force(const fish_params *p, const te_kin *te, double wv)
{
	if (!p->fluid_on)
		return 0;
	double w = te->w - wv;
	return -0.5 * p->shed_gain * p->rho_kgm3 * te->h * te->c * w *
	       (fabs(w) + p->shed_speed_gain * fabs(te->u));
}

static void hydro_forces(const fish_params *p, const link *L, const double *qd, double wake_v,
			 double spin_f, const double *qcirc, double *Q, double *shed)
{
	if (!p->fluid_on)
		return;
	double rho = p->rho_kgm3;
	for (int k = 0; k < n_links(p); k++) {
		const link *l = &L[k];
		double u = dot6(l->ju, qd), w = dot6(l->jw, qd), om = dot6(l->jo, qd);
		double half = 0.5 * (l->x1 - l->x0), mid = 0.5 * (l->x1 + l->x0);
		for (int i = 0; i < 3; i++) {
			double x = mid + half * gl_x[i], ds = half * gl_w[i], h = link_h(l, x);
			/* the body's lateral drag is taken relative to the fluid its
			 * yaw has entrained , turning about the rotor centre */
			double wl = w + (k == 0 ? om - spin_f : om) * x;
			double fw = -0.5 * rho * l->cdn * h * ds * fabs(wl) * wl;
			double fu = -0.5 * rho * p->cf_skin * 2 * h * ds * fabs(u) * u;
			add_force(l, x, fu, fw, Q);
		}
		if (k == 0) {
			double fa = -0.5 * rho * p->cd_axial * p->body_width_m * p->body_h_m *
				    fabs(u) * u;
			add_force(l, 0, fa, 0, Q);
		}
	}
	if (qcirc) { /* panel fidelity: the circulatory loads come from the panel method */
		for (int j = 0; j < FISH_NQ; j++)
			Q[j] += qcirc[j];
		if (shed)
			*shed = 0;
		return;
	}
	te_kin te;
	te_velocity(p, L, qd, &te);
	/* Lighthill reactive thrust: the wake carries lateral momentum away */
	double mte = rho * M_PI * te.h * te.h / 2 * p->ext.added_mass_scale;
	double thrust = 0.5 * p->thrust_gain * mte * te.w * te.w;
	double fs = shed_force(p, &te, wake_v);
	add_force(te.l, te.x, thrust, fs, Q);
	if (shed)
		*shed = fs;
}

/* --------------------------------------------------------------- motor */

static double motor_duty(const fish_state *s, const fish_inputs *in, double psid)
{
	const fish_params *p = &s->p;
	double d;
	if (in->mode == FISH_DRIVE_COAST)
		return NAN; /* the circuit open: no duty, no current (motor_torque) */
	if (in->mode == FISH_DRIVE_SPEED) {
		double tgt = in->wheel_cmd_radps * (1 + p->ext.rotor_err_frac);
		d = tgt / p->rotor_max_radps + p->speed_kp * (tgt - psid);
	} else {
		d = in->duty;
	}
	if (!isfinite(d))
		d = 0;
	return d > 1 ? 1 : d < -1 ? -1 : d;
}

static double motor_torque(const fish_params *p, double duty, double psid)
{
	double ke = p->motor_ke_vs;
	double fr = p->rotor_fric_nms * psid;
	if (p->ext.bearing_visc_nms != 0 || p->ext.bearing_coul_nm != 0)   /* a damaged bearing */
		fr += p->ext.bearing_visc_nms * psid +
		      p->ext.bearing_coul_nm * psid / sqrt(psid * psid + 0.0025);   /* smooth sign, 0.05 rad/s */
	if (isnan(duty)) /* coasting: the bearing's friction alone */
		return -fr;
	return ke * (duty * p->motor_vbat_v - ke * psid) / p->motor_r_ohm - fr;
}

/* ------------------------------------------------------------ dynamics */

#define NY (2 * FISH_NQ + 2)

/* y = (q, mom, wake_n); the right-hand side at fixed duty. */
static int deriv(const fish_params *p, const double *y, double duty, const double *qcirc,
		 double *dy)
{
	link L[NL];
	double qd[FISH_NQ], Q[FISH_NQ] = {0};
	const double *q = y, *mom = y + FISH_NQ;
	int rc = velocities(p, q, mom, L, qd);
	if (rc)
		return rc;
	/* a current (fault.current): the fluid terms see each link's velocity
	 * relative to the water, a uniform translation taken off (the hinge and
	 * turn rates are the water's too) */
	double qf[FISH_NQ];
	memcpy(qf, qd, sizeof qf);
	qf[QX] -= p->ext.current_mps[0], qf[QY] -= p->ext.current_mps[1];
	hydro_forces(p, L, qf, y[2 * FISH_NQ], y[2 * FISH_NQ + 1], qcirc, Q, NULL);
	Q[QPSI] += motor_torque(p, duty, qd[QPSI]);
	Q[QTH] += p->ext.dist_yaw_nm;   /* a pure couple: the same about any point */
	for (int k = 0; k < p->n_seg; k++)
		Q[QB1 + k] -= p->hinge_damp_nms * qd[QB1 + k] + p->ext.dist_hinge_k * q[QB1 + k];
	for (int j = 0; j < FISH_NQ; j++)
		dy[j] = dof_free(p, j) ? qd[j] : 0;
	dy[FISH_NQ + QX] = Q[QX];
	dy[FISH_NQ + QY] = Q[QY];
	dy[FISH_NQ + QTH] = Q[QTH] + q[QX] * Q[QY] - q[QY] * Q[QX];
	dy[FISH_NQ + QPSI] = Q[QPSI];
	/* hinge momenta: dT/dbeta at fixed qdot.  Turning hinge j rotates the
	 * velocity (u, w) of every link aft of it by the same angle, so
	 * d(u, w)/dbeta_j = (w_j, -u_j) for link j, carried aft by the hinges. */
	double v[NL][3];
	for (int k = 0; k < n_links(p); k++) {
		v[k][0] = dot6(L[k].ju, qd);
		v[k][1] = dot6(L[k].jw, qd);
		v[k][2] = dot6(L[k].jo, qd);
	}
	for (int j = 0; j < 2; j++) {
		dy[FISH_NQ + QB1 + j] = 0;
		if (!dof_free(p, QB1 + j))
			continue;
		double du = v[j + 1][1], dw = -v[j + 1][0], dT = 0;
		for (int k = j + 1; k < n_links(p); k++) {
			if (k > j + 1) { /* carried through hinge k-1 */
				double b = q[QB1 + k - 1], cb = cos(b), sb = sin(b);
				double u2 = cb * du + sb * dw, w2 = -sb * du + cb * dw;
				du = u2, dw = w2;
			}
			double(*g)[3] = L[k].g;
			double gu = g[0][0] * v[k][0] + g[0][1] * v[k][1] + g[0][2] * v[k][2];
			double gw = g[1][0] * v[k][0] + g[1][1] * v[k][1] + g[1][2] * v[k][2];
			dT += gu * du + gw * dw;
		}
		dy[FISH_NQ + QB1 + j] = dT + Q[QB1 + j];
	}
	/* wake memory: the near wake takes up a share of the TE velocity and
	 * relaxes with tau (in the frame of the last link, as the link turns) */
	te_kin te;
	te_velocity(p, L, qf, &te);
	double tau = p->ext.wake_tau_s;
	dy[2 * FISH_NQ] = tau > 1e-6 && p->fluid_on && !qcirc
				  ? (p->ext.wake_entrain * te.w - y[2 * FISH_NQ]) / tau
				  : 0;
	double ts = p->spin_tau_s;
	dy[2 * FISH_NQ + 1] = ts > 1e-6 && p->fluid_on
				      ? (p->spin_entrain * qd[QTH] - y[2 * FISH_NQ + 1]) / ts
				      : 0;
	return 0;
}

static void pack(const fish_state *s, double *y)
{
	memcpy(y, s->q, sizeof s->q);
	memcpy(y + FISH_NQ, s->mom, sizeof s->mom);
	y[2 * FISH_NQ] = s->wake_v;
	y[2 * FISH_NQ + 1] = s->spin_f;
}

static void unpack(fish_state *s, const double *y)
{
	memcpy(s->q, y, sizeof s->q);
	memcpy(s->mom, y + FISH_NQ, sizeof s->mom);
	s->wake_v = y[2 * FISH_NQ];
	s->spin_f = y[2 * FISH_NQ + 1];
}

/* Hinge stops: clamp the angle and apply a joint-space impulse that leaves
 * the hinge rate at -e times its outward value; the impulse acts on the hinge
 * coordinate only, so linear and angular momentum are untouched, and the
 * restitution is lowered until the kinetic energy does not rise. */
static void hinge_stops(fish_state *s)
{
	const fish_params *p = &s->p;
	for (int k = 0; k < p->n_seg; k++) {
		int j = QB1 + k, was = s->at_stop[k];
		double bm = p->ext.hinge_broken[k] >= 0.5 ? FISH_BROKEN_STOP_RAD : p->seg[k].beta_max_rad;
		s->at_stop[k] = 0;
		if (!dof_free(p, j) || fabs(s->q[j]) <= bm)
			continue;
		s->at_stop[k] = 1;
		link L[NL];
		double qd[FISH_NQ], M[FISH_NQ][FISH_NQ], ej[FISH_NQ] = {0}, mi[FISH_NQ];
		if (velocities(p, s->q, s->mom, L, qd))
			continue;
		double e0 = kinetic(p, L, qd);
		double side = s->q[j] > 0 ? 1 : -1;
		s->q[j] = side * bm;
		if (velocities(p, s->q, s->mom, L, qd))
			continue;
		if (qd[j] * side <= 0)
			continue;
		mass_matrix(p, L, M);
		ej[j] = 1;
		chol_solve(M, ej, mi); /* column j of M^-1 */
		double mom0 = s->mom[j];
		for (double e = p->restitution;; e = e > 0.01 ? 0.5 * e : 0) {
			double lam = -(1 + e) * qd[j] / mi[j];
			s->mom[j] = mom0 + lam;
			double qn[FISH_NQ];
			if (velocities(p, s->q, s->mom, L, qn) || kinetic(p, L, qn) <= e0 || e == 0)
				break;
		}
		s->contacts++;
		s->impacts += !was; /* an arrival, not the stop holding a hinge that rests on it */
	}
}

int fish_init(fish_state *s, const fish_params *p, uint64_t seed)
{
	if (!s || !p || p->n_seg < 0 || p->n_seg > FISH_MAX_SEG)
		return -EINVAL;
	memset(s, 0, sizeof *s);
	s->p = *p;
	plant_rng_seed(&s->rng, seed);
	return 0;
}

void fish_set_qdot(fish_state *s, const double qd_in[FISH_NQ])
{
	link L[NL];
	double M[FISH_NQ][FISH_NQ], qd[FISH_NQ];
	for (int i = 0; i < FISH_NQ; i++)   /* a locked DOF does not move */
		qd[i] = dof_free(&s->p, i) ? qd_in[i] : 0;
	build_links(&s->p, s->q, L);
	mass_matrix(&s->p, L, M);
	for (int i = 0; i < FISH_NQ; i++) {
		double acc = 0;
		for (int j = 0; j < FISH_NQ; j++)
			acc += M[i][j] * qd[j];
		s->mom[i] = dof_free(&s->p, i) ? acc : 0;
	}
	/* theta row of M qdot is the momentum about the rotor centre */
	s->mom[QTH] += s->q[QX] * s->mom[QY] - s->q[QY] * s->mom[QX];
}

int fish_set_params_live(fish_state *s, const fish_params *p)
{
	/* A coordinate that a fault locks keeps the others' momenta (the lock's
	 * impulse acts on its own coordinate alone); one that it frees starts
	 * at rest relative to its neighbours: the velocities carry on, its own
	 * rate 0, and the momenta follow from the unlocked mass matrix. */
	int freed = 0;
	for (int j = 0; j < FISH_NQ; j++)
		freed |= !dof_free(&s->p, j) && dof_free(p, j);
	double qd[FISH_NQ];
	if (freed)
		fish_qdot(s, qd);
	s->p = *p;
	if (freed)
		fish_set_qdot(s, qd);
	return 0;
}

void fish_set_velocity(fish_state *s, double u_mps, double v_mps, double r_radps)
{
	double qd[FISH_NQ] = {0};
	double c = cos(s->q[QTH]), sn = sin(s->q[QTH]);
	qd[QX] = u_mps * c - v_mps * sn;
	qd[QY] = u_mps * sn + v_mps * c;
	qd[QTH] = r_radps;
	fish_set_qdot(s, qd);
}

static int step_held(fish_state *s, const fish_inputs *in, double dt, const double *qcirc);

int fish_step(fish_state *s, const fish_inputs *in, double dt)
{
	return step_held(s, in, dt, NULL);
}

/* One RK4 step; qcirc (panel fidelity) holds the circulatory generalised
 * forces over the step, NULL for the reduced model's own terms. */
static int step_held(fish_state *s, const fish_inputs *in, double dt, const double *qcirc)
{
	if (!s || !in || !(dt > 0) || dt > 0.1)
		return -EINVAL;
	double y[NY], k1[NY], k2[NY], k3[NY], k4[NY], yt[NY], qd[FISH_NQ];
	link L[NL];
	if (velocities(&s->p, s->q, s->mom, L, qd))
		return -EDOM;
	double duty = motor_duty(s, in, qd[QPSI]);
	pack(s, y);
	int rc = deriv(&s->p, y, duty, qcirc, k1);
	for (int i = 0; i < NY; i++)
		yt[i] = y[i] + 0.5 * dt * k1[i];
	rc |= deriv(&s->p, yt, duty, qcirc, k2);
	for (int i = 0; i < NY; i++)
		yt[i] = y[i] + 0.5 * dt * k2[i];
	rc |= deriv(&s->p, yt, duty, qcirc, k3);
	for (int i = 0; i < NY; i++)
		yt[i] = y[i] + dt * k3[i];
	rc |= deriv(&s->p, yt, duty, qcirc, k4);
	if (rc)
		return -EDOM;
	for (int i = 0; i < NY; i++) {
		y[i] += dt / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
		if (!isfinite(y[i]))
			return -EDOM; /* the state is left as it was */
	}
	/* A state no robot reaches is a diverging model (e.g. the panel
	 * fidelity at a span whose circulatory hinge loads outweigh the tail's
	 * inertia, MODEL.md): refused at once, not some hundred steps later
	 * when it overflows.  The wheel tops out at 14.4 rad/s, the paper's
	 * experiments swing a hinge at 13 rad/s at most and swim at 0.2 m/s:
	 * the bounds are some 40 and 50 times those. */
	if (velocities(&s->p, y, y + FISH_NQ, L, qd))
		return -EDOM;
	for (int i = 0; i < FISH_NQ; i++)
		if (fabs(qd[i]) > (i < QTH ? FISH_V_MAX_MPS : FISH_W_MAX_RADPS))
			return -EDOM;
	unpack(s, y);
	if (!(s->p.ext.wake_tau_s > 1e-6) || qcirc)
		s->wake_v = 0; /* memory off: the fluid at the TE is at rest */
	if (!(s->p.spin_tau_s > 1e-6))
		s->spin_f = 0;
	hinge_stops(s);
	if (velocities(&s->p, s->q, s->mom, L, qd) == 0) {
		double Q[FISH_NQ] = {0};
		qd[QX] -= s->p.ext.current_mps[0], qd[QY] -= s->p.ext.current_mps[1];   /* relative to the water */
		hydro_forces(&s->p, L, qd, s->wake_v, s->spin_f, qcirc, Q, &s->shed_n);
	}
	s->duty = duty;
	s->tau_m_nm = motor_torque(&s->p, duty, qd[QPSI]);
	s->t_s += dt;
	return 0;
}

void fish_qdot(const fish_state *s, double qd[FISH_NQ])
{
	link L[NL];
	if (velocities(&s->p, s->q, s->mom, L, qd))
		memset(qd, 0, sizeof(double) * FISH_NQ);
}

double fish_energy(const fish_state *s)
{
	link L[NL];
	double qd[FISH_NQ];
	if (velocities(&s->p, s->q, s->mom, L, qd))
		return NAN;
	return kinetic(&s->p, L, qd);
}

double fish_ang_mom(const fish_state *s)
{
	return s->mom[QTH];
}

/* One sample of reading k's noise of stationary SD sd: white, or AR(1). */
static double noise(fish_state *s, int k, double sd)
{
	if (!(sd > 0))
		return 0;
	double a = s->p.ext.noise_ar1, w = plant_rng_normal(&s->rng);
	if (!(a > 0))
		return sd * w;
	s->nz[k] = a * s->nz[k] + sqrt(1 - a * a) * w;
	return sd * s->nz[k];
}

void fish_outputs_get(fish_state *s, fish_outputs *o)
{
	double qd[FISH_NQ];
	const fish_ext *e = &s->p.ext;
	fish_qdot(s, qd);
	memset(o, 0, sizeof *o);
	double c = cos(s->q[QTH]), sn = sin(s->q[QTH]);
	o->x_m = s->q[QX];
	o->y_m = s->q[QY];
	o->theta_rad = s->q[QTH];
	o->u_mps = qd[QX] * c + qd[QY] * sn;
	o->v_mps = -qd[QX] * sn + qd[QY] * c;
	o->r_radps = qd[QTH];
	o->wheel_angle_rad = s->q[QPSI];
	o->wheel_rate_radps = qd[QPSI];
	double sd = e->gyro_noise_radps;
	o->gyro_body_radps = qd[QTH] + e->gyro_bias_body_radps + noise(s, 0, sd);
	double w = qd[QTH];
	for (int k = 0; k < s->p.n_seg; k++) {
		w += qd[QB1 + k];
		o->beta_rad[k] = s->q[QB1 + k];
		o->beta_rate_radps[k] = qd[QB1 + k];
		o->gyro_tail_radps[k] = w + e->gyro_bias_tail_radps + noise(s, 1 + k, sd);
	}
	o->wake_force_n = s->shed_n;
	o->wake_v_mps = s->wake_v;
	o->spin_f_radps = s->spin_f;
	o->motor_torque_nm = s->tau_m_nm;
	double i_a = isnan(s->duty) ? 0 /* coasting: the circuit open */
				    : (s->duty * s->p.motor_vbat_v - s->p.motor_ke_vs * qd[QPSI]) / s->p.motor_r_ohm;
	o->motor_current_a = i_a + noise(s, 3, e->i_noise_a);
	o->duty = isnan(s->duty) ? 0 : s->duty;
}

/* ------------------------------------------------------- panel fidelity */

int fish_panel_init(fish_panel *fp, const fish_params *p, double dt)
{
	if (!fp || !p || !(dt > 0) || !(p->panel_span_m > 0))
		return -EINVAL;
	int tail = p->ext.tail_free >= 0.5 ? p->n_seg : 0;
	memset(fp, 0, sizeof *fp);
	double c = p->length_total_m, xp = p->x_nose_m / c;
	panel_geom g;
	int rc = panel_geom_naca(&g, 0.30, c, p->panel_n, xp, tail ? p->body_len_m / c : 0);
	if (!rc && tail == 2)
		rc = panel_geom_hinge2(&g, xp, (p->body_len_m + p->seg[0].len_m) / c);
	if (rc)
		return rc;
	long every = lround(p->panel_dt_s / dt);
	if (every < 1 || every > 1000)
		return -EINVAL;
	panel_cfg pc;
	panel_cfg_default(&pc);
	pc.u_inf = 0; /* the stream frame is the world: still water */
	pc.rho = p->rho_kgm3;
	pc.dt = (double)every * dt;
	pc.wake_max = p->panel_wake_max;
	pc.merge_near = 1;
	pc.core_frac = 0.05;
	if ((rc = panel_sim_init(&fp->full, &g, &pc)))
		return rc;
	g.sharp_te = 0; /* no Kutta condition, no circulation, no wake */
	if ((rc = panel_sim_init(&fp->nc, &g, &pc)))
		return rc;
	fp->nc.share = &fp->full; /* the same outline: one set of influence matrices */
	fp->dt = dt;
	fp->every = (int)every;
	fp->span_m = p->panel_span_m;
	fp->tail = tail;
	return 0;
}

int fish_panel_loads(fish_panel *fp, const fish_state *s, double Q[FISH_NQ])
{
	double qd[FISH_NQ];
	fish_qdot(s, qd);
	/* the world frame (x, y, z down) is right-handed, so it serves as the
	 * stream frame as it is; the outline's +x points to its trailing edge */
	panel_kin k = {s->q[QX], s->q[QY], s->q[QTH] + M_PI, qd[QX], qd[QY], qd[QTH],
		       fp->tail ? s->q[QB1] : 0, fp->tail ? qd[QB1] : 0,
		       fp->tail > 1 ? s->q[QB2] : 0, fp->tail > 1 ? qd[QB2] : 0};
	int rc = panel_sim_step(&fp->full, &k, NULL);
	if (!rc)
		rc = panel_sim_step(&fp->nc, &k, NULL);
	if (rc)
		return rc;
	const panel_sim *a = &fp->full, *b = &fp->nc;
	double ct = cos(k.th), st_ = sin(k.th), h1 = a->g.hinge_x;
	double hx = k.x0 + ct * h1, hy = k.y0 + st_ * h1;
	double h2x = 0, h2y = 0; /* the second hinge, carried by the first */
	if (fp->tail > 1) {
		double d = a->g.hinge2_x - h1, lx = h1 + cos(k.beta) * d, ly = sin(k.beta) * d;
		h2x = k.x0 + ct * lx - st_ * ly, h2y = k.y0 + st_ * lx + ct * ly;
	}
	double fx = 0, fy = 0, mz = 0, mh = 0, mh2 = 0;
	for (int i = 0; i < a->n; i++) {
		double pr = a->cp[i] - b->cp[i]; /* u_inf = 0: cp holds the pressure */
		double nx = -a->ty[i], ny = a->tx[i];
		double fxi = -pr * a->len[i] * nx, fyi = -pr * a->len[i] * ny;
		fx += fxi, fy += fyi;
		mz += (a->xm[i] - k.x0) * fyi - (a->ym[i] - k.y0) * fxi;
		if (fp->tail && a->tail_panel[i])
			mh += (a->xm[i] - hx) * fyi - (a->ym[i] - hy) * fxi;
		if (fp->tail > 1 && a->tail2_panel[i])
			mh2 += (a->xm[i] - h2x) * fyi - (a->ym[i] - h2y) * fxi;
	}
	memset(Q, 0, sizeof(double) * FISH_NQ);
	Q[QX] = fp->span_m * fx;
	Q[QY] = fp->span_m * fy;
	Q[QTH] = fp->span_m * mz;
	if (fp->tail)
		Q[QB1] = fp->span_m * mh;
	if (fp->tail > 1)
		Q[QB2] = fp->span_m * mh2;
	memcpy(fp->q_circ, Q, sizeof fp->q_circ);
	return 0;
}

int fish_step_panel(fish_state *s, fish_panel *fp, const fish_inputs *in, double dt)
{
	if (!s || !fp || !in || !(fabs(dt - fp->dt) <= 1e-9 * fp->dt))
		return -EINVAL;
	if (s->p.fluid_on && fp->count++ % fp->every == 0) {
		double Q[FISH_NQ];
		int rc = fish_panel_loads(fp, s, Q);
		if (rc)
			return rc;
	}
	return step_held(s, in, dt, fp->q_circ);
}
