/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * cmd_panel.c - `hil panel`: the unsteady panel method alone on a prescribed
 * foil motion, printing CL, CM and circulation against time.
 */
#include "hil_cmd.h"

#include "fish/panel.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define DEG (M_PI / 180)

typedef struct panel_opts {
	panel_motion_kind kind;
	double amp, k, pivot, alpha_deg, tail_amp_deg, tail_lag_deg, body_amp_deg;
	double thickness, hinge, periods, time, dt, spp, core, shed;
	int panels, wake_max, every, json, apm_sweep;
	panel_lag_reading reading;
} panel_opts;

static void usage(FILE *f, const char *name)
{
	fprintf(f,
		"usage: %s [--motion heave|pitch|impulsive|bodytail] [OPTIONS]\n"
		"\n"
		"Runs the 2-D unsteady panel method (Hess-Smith source panels with a constant\n"
		"vortex, unsteady Bernoulli, the unsteady Kutta condition of Eq. (4), one point\n"
		"vortex shed per step, a free wake bounded by circulation-conserving merging)\n"
		"on a foil of unit chord in a unit free stream, and prints CL, CM (about the\n"
		"pivot, nose-up positive for heave/pitch) and the bound and wake circulation\n"
		"against time, then the first harmonic against Theodorsen (heave, pitch) or\n"
		"the lift against Wagner (impulsive), or AP_m (bodytail, Eqs. 6-7).\n"
		"\n"
		"motions:\n"
		"  heave      y = amp sin(w t), amp in chords (default 0.02)\n"
		"  pitch      alpha = alpha + amp sin(w t) about --pivot, amp in deg (default 1)\n"
		"  impulsive  started from rest at --alpha (default 2 deg)\n"
		"  bodytail   Fig. 10: NACA 0030, body 15 deg about 0.3 c at w = 2 pi in a\n"
		"             stream of 0.5 c/s, last quarter a tail of --tail-amp lagging\n"
		"             the body by --tail-lag (this motion fixes k and thickness)\n"
		"\n"
		"options:\n"
		"  --amp X          amplitude (see motions)\n"
		"  --k X            reduced frequency w b / U, b the semichord (default 0.5)\n"
		"  --pivot X        pitch axis, fraction of chord from the LE (default 0.25);\n"
		"                   bodytail: the point the body turns about, also the moment's\n"
		"                   reference (default 0.3, the rotor's, near the robot's centre\n"
		"                   of mass; 0.42 is the section's area centroid)\n"
		"  --alpha DEG      mean / starting angle of attack (default 0, impulsive 2)\n"
		"  --tail-amp DEG   bodytail tail amplitude relative to the body (default 45)\n"
		"  --tail-lag DEG   bodytail phase lag of the tail (default 180)\n"
		"  --lag-reading R  bodytail: how the lag is read (default lag):\n"
		"                     lag       the hinge angle lags the body angle\n"
		"                     lead      the hinge angle leads the body angle\n"
		"                     abs-lag   the tail's absolute rate (its gyro) lags the body's\n"
		"                     abs-lead  the tail's absolute rate leads the body's\n"
		"                   (--tail-amp stays relative to the body; the abs readings\n"
		"                   need --tail-amp > the body's 15 deg)\n"
		"  --apm-sweep      bodytail: AP_m against lag 0..180 for 30 and 45 deg\n"
		"  --thickness T    NACA 00xx thickness ratio (default 0.06)\n"
		"  --panels N       panels, even, 8..%d (default 64)\n"
		"  --periods P      periods to run (default 4; impulsive: --time)\n"
		"  --time T         run time in chord transits (impulsive default 10)\n"
		"  --steps-per-period N  time steps per period (default 120)\n"
		"  --dt X           time step (impulsive default 0.02)\n"
		"  --wake-max N     wake vortices kept, older ones merged (default 256)\n"
		"  --core X         wake vortex core radius in chords (default 0.05 bodytail,\n"
		"                   0.01 otherwise)\n"
		"  --shed-frac X    the new vortex sits at X of the trailing edge's path in\n"
		"                   one step relative to the fluid (default 0.3)\n"
		"  --every N        print every N-th step (default 1)\n"
		"  --json           one JSON document instead of the table\n"
		"\n"
		"examples:\n"
		"  %s --motion heave --amp 0.02 --k 0.5\n"
		"  %s --motion impulsive --alpha 2 --time 10 --every 25\n"
		"  %s --motion bodytail --tail-amp 45 --tail-lag 160 --json\n"
		"  %s --motion bodytail --apm-sweep --lag-reading abs-lead\n"
		"\n"
		"exit status: 0 ok, 1 solver failure, 2 bad arguments.\n",
		name, PANEL_MAX_N, name, name, name, name);
}

static int num(const char *name, const char *opt, const char *v, double lo, double hi,
	       double *out)
{
	char *end;
	if (!v) {
		fprintf(stderr, "%s: %s needs a value\n", name, opt);
		return -EINVAL;
	}
	errno = 0;
	double d = strtod(v, &end);
	if (errno || end == v || *end || !(d >= lo && d <= hi)) {
		fprintf(stderr, "%s: %s '%s': expected a number in [%g, %g]\n", name, opt, v, lo, hi);
		return -EINVAL;
	}
	*out = d;
	return 0;
}

static int parse(int argc, char **argv, panel_opts *o)
{
	const char *name = argv[0];
	memset(o, 0, sizeof *o);
	o->kind = PANEL_PITCH;
	o->amp = NAN, o->k = 0.5, o->pivot = NAN, o->alpha_deg = NAN;
	o->tail_amp_deg = 45, o->tail_lag_deg = 180, o->body_amp_deg = 15;
	o->thickness = 0.06, o->hinge = 0.75, o->periods = 4, o->time = NAN, o->dt = NAN;
	o->spp = 120, o->panels = 64, o->wake_max = 256, o->every = 1;
	o->core = NAN, o->shed = NAN;
	for (int i = 1; i < argc; i++) {
		const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
		double d;
		int rc = 0, used = 1;
		if (!strcmp(a, "--json")) {
			o->json = 1, used = 0;
		} else if (!strcmp(a, "--apm-sweep")) {
			o->apm_sweep = 1, used = 0;
		} else if (!strcmp(a, "--lag-reading")) {
			int r = PANEL_LAG_READINGS;
			for (int j = 0; v && j < PANEL_LAG_READINGS; j++)
				if (!strcmp(v, panel_lag_reading_name[j]))
					r = j;
			if (r == PANEL_LAG_READINGS) {
				fprintf(stderr, "%s: --lag-reading takes lag, lead, abs-lag or abs-lead, not '%s'\n",
					name, v ? v : "(nothing)");
				return -EINVAL;
			}
			o->reading = (panel_lag_reading)r;
		} else if (!strcmp(a, "--motion")) {
			if (v && !strcmp(v, "heave"))
				o->kind = PANEL_HEAVE;
			else if (v && !strcmp(v, "pitch"))
				o->kind = PANEL_PITCH;
			else if (v && !strcmp(v, "impulsive"))
				o->kind = PANEL_IMPULSIVE;
			else if (v && !strcmp(v, "bodytail"))
				o->kind = PANEL_BODYTAIL;
			else {
				fprintf(stderr, "%s: --motion '%s': expected heave, pitch, impulsive or bodytail\n",
					name, v ? v : "");
				return -EINVAL;
			}
		} else if (!strcmp(a, "--amp")) {
			rc = num(name, a, v, 0, 90, &o->amp);
		} else if (!strcmp(a, "--k")) {
			rc = num(name, a, v, 1e-3, 20, &o->k);
		} else if (!strcmp(a, "--pivot")) {
			rc = num(name, a, v, -1, 2, &o->pivot);
		} else if (!strcmp(a, "--alpha")) {
			rc = num(name, a, v, -30, 30, &o->alpha_deg);
		} else if (!strcmp(a, "--tail-amp")) {
			rc = num(name, a, v, 0, 60, &o->tail_amp_deg);
		} else if (!strcmp(a, "--tail-lag")) {
			rc = num(name, a, v, -360, 360, &o->tail_lag_deg);
		} else if (!strcmp(a, "--thickness")) {
			rc = num(name, a, v, 0.01, 0.5, &o->thickness);
		} else if (!strcmp(a, "--panels")) {
			rc = num(name, a, v, 8, PANEL_MAX_N, &d);
			o->panels = (int)d;
			if (!rc && (o->panels % 2 || o->panels != d)) {
				fprintf(stderr, "%s: --panels '%s': expected an even integer\n", name, v);
				rc = -EINVAL;
			}
		} else if (!strcmp(a, "--periods")) {
			rc = num(name, a, v, 0.1, 1000, &o->periods);
		} else if (!strcmp(a, "--time")) {
			rc = num(name, a, v, 1e-3, 1e4, &o->time);
		} else if (!strcmp(a, "--steps-per-period")) {
			rc = num(name, a, v, 8, 10000, &o->spp);
		} else if (!strcmp(a, "--dt")) {
			rc = num(name, a, v, 1e-5, 1, &o->dt);
		} else if (!strcmp(a, "--wake-max")) {
			rc = num(name, a, v, 2, PANEL_MAX_WAKE, &d);
			o->wake_max = (int)d;
		} else if (!strcmp(a, "--core")) {
			rc = num(name, a, v, 1e-4, 0.5, &o->core);
		} else if (!strcmp(a, "--shed-frac")) {
			rc = num(name, a, v, 0.05, 1.5, &o->shed);
		} else if (!strcmp(a, "--every")) {
			rc = num(name, a, v, 1, 1e9, &d);
			o->every = (int)d;
		} else {
			fprintf(stderr, "%s: unknown option '%s'; see --help\n", name, a);
			return -EINVAL;
		}
		if (rc)
			return rc;
		i += used;
	}
	return 0;
}

static panel_sim sim; /* ~0.5 MB: static, the solver never allocates */

static int run_sweep(const panel_opts *o)
{
	panel_apm_result r;
	int rc = panel_bodytail_apm_ex(&sim, 0, 0, o->panels, (int)o->spp, o->core, o->shed,
				       o->pivot, &r);
	if (rc)
		return rc;
	const char *rd = panel_lag_reading_name[o->reading];
	if (o->json)
		printf("{\"lag_reading\": \"%s\", \"rigid_apm\": %.4f, \"sweep\": [", rd, r.apm);
	else
		printf("rigid foil: AP_m %.3f\nlag read as '%s'; hinge lag: the lag of the hinge angle "
		       "behind the body's\n%8s %8s %8s %12s %12s\n",
		       r.apm, rd, "lag_deg", "At=30", "At=45", "hinge_lag30", "hinge_lag45");
	for (int lag = 0; lag <= 180; lag += 10) {
		double a[2], hl[2];
		for (int j = 0; j < 2; j++) {
			double at = (j ? 45 : 30) * DEG;
			hl[j] = panel_rel_lag(o->reading, o->body_amp_deg * DEG, at, lag * DEG);
			rc = panel_bodytail_apm_ex(&sim, at, hl[j], o->panels, (int)o->spp, o->core,
						   o->shed, o->pivot, &r);
			if (rc)
				return rc;
			a[j] = r.apm;
		}
		if (o->json)
			printf("%s{\"lag_deg\": %d, \"apm_30\": %.4f, \"apm_45\": %.4f, "
			       "\"hinge_lag30_deg\": %.2f, \"hinge_lag45_deg\": %.2f}",
			       lag ? ", " : "", lag, a[0], a[1], hl[0] / DEG, hl[1] / DEG);
		else
			printf("%8d %8.3f %8.3f %12.1f %12.1f\n", lag, a[0], a[1], hl[0] / DEG,
			       hl[1] / DEG);
	}
	if (o->json)
		printf("]}\n");
	return 0;
}

int cmd_panel(int argc, char **argv)
{
	const char *name = argv[0];
	for (int i = 1; i < argc; i++)
		if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
			usage(stdout, name);
			return HIL_EXIT_OK;
		}
	panel_opts o;
	if (parse(argc, argv, &o))
		return HIL_EXIT_BADINPUT;
	if (o.reading != PANEL_LAG_REL && o.kind != PANEL_BODYTAIL) {
		fprintf(stderr, "%s: --lag-reading needs --motion bodytail\n", name);
		return HIL_EXIT_BADINPUT;
	}
	if ((o.reading == PANEL_LAG_ABS || o.reading == PANEL_LEAD_ABS) && !o.apm_sweep &&
	    o.tail_amp_deg <= o.body_amp_deg) {
		fprintf(stderr, "%s: --lag-reading %s needs --tail-amp > %g deg (the body's)\n", name,
			panel_lag_reading_name[o.reading], o.body_amp_deg);
		return HIL_EXIT_BADINPUT;
	}
	if (o.kind == PANEL_BODYTAIL && o.apm_sweep)
		return run_sweep(&o) ? HIL_EXIT_RUNTIME : HIL_EXIT_OK;
	if (o.apm_sweep) {
		fprintf(stderr, "%s: --apm-sweep needs --motion bodytail\n", name);
		return HIL_EXIT_BADINPUT;
	}
	panel_geom g;
	panel_cfg c;
	panel_motion m = {o.kind, 0, 0, 0, 0, 0, 0};
	panel_cfg_default(&c);
	c.wake_max = o.wake_max;
	double alpha = isnan(o.alpha_deg) ? (o.kind == PANEL_IMPULSIVE ? 2 : 0) : o.alpha_deg;
	m.alpha_m = alpha * DEG;
	double pivot = o.kind == PANEL_HEAVE || o.kind == PANEL_IMPULSIVE || isnan(o.pivot) ? 0.25
										: o.pivot;
	double thick = o.thickness, hinge = 0;
	if (o.kind == PANEL_BODYTAIL) {
		thick = 0.30, pivot = isnan(o.pivot) ? 0.3 : o.pivot;
		hinge = o.tail_amp_deg > 0 ? o.hinge : 0;
		c.u_inf = 0.5, c.core_frac = 0.05;
		m.omega = 2 * M_PI, m.a0 = o.body_amp_deg * DEG;
		m.tail_amp = o.tail_amp_deg * DEG;
		m.tail_lag = panel_rel_lag(o.reading, m.a0, m.tail_amp, o.tail_lag_deg * DEG);
	} else if (o.kind == PANEL_HEAVE) {
		m.omega = 2 * o.k, m.h0 = isnan(o.amp) ? 0.02 : o.amp;
	} else if (o.kind == PANEL_PITCH) {
		m.omega = 2 * o.k, m.a0 = (isnan(o.amp) ? 1 : o.amp) * DEG;
	}
	if (!isnan(o.core))
		c.core_frac = o.core;
	if (!isnan(o.shed))
		c.shed_frac = o.shed;
	if (panel_geom_naca(&g, thick, 1, o.panels, pivot, hinge)) {
		fprintf(stderr, "%s: cannot build the foil (panels %d, thickness %g)\n", name, o.panels,
			thick);
		return HIL_EXIT_BADINPUT;
	}
	double T = m.omega > 0 ? 2 * M_PI / m.omega : 0, tend;
	if (o.kind == PANEL_IMPULSIVE) {
		c.dt = isnan(o.dt) ? 0.02 : o.dt;
		tend = isnan(o.time) ? 10 : o.time;
	} else {
		c.dt = isnan(o.dt) ? T / o.spp : o.dt;
		tend = isnan(o.time) ? o.periods * T : o.time;
	}
	long nsteps = lround(tend / c.dt);
	if (panel_sim_init(&sim, &g, &c)) {
		fprintf(stderr, "%s: bad solver configuration\n", name);
		return HIL_EXIT_BADINPUT;
	}
	/* nose-up CM for heave/pitch (clockwise); ccw moment for bodytail */
	double cm_sign = o.kind == PANEL_BODYTAIL ? 1 : -1;
	if (o.json)
		printf("{\"motion\": \"%s\", \"k\": %.6g, \"panels\": %d, \"dt\": %.6g, \"wake_max\": %d, "
		       "\"samples\": [",
		       o.kind == PANEL_HEAVE ? "heave" : o.kind == PANEL_PITCH ? "pitch"
				: o.kind == PANEL_IMPULSIVE ? "impulsive" : "bodytail",
		       o.kind == PANEL_BODYTAIL ? 2 * M_PI : o.k, o.panels, c.dt, c.wake_max);
	else
		printf("%10s %10s %10s %12s %12s %6s\n", "t", "CL", "CM", "Gamma_b", "Gamma_wake", "nw");
	double complex_re = 0, complex_im = 0, ip = 0, ia = 0, kel = 0;
	long cnt = 0, printed = 0;
	for (long i = 0; i < nsteps; i++) {
		panel_kin k;
		panel_loads L;
		double t = i * c.dt;
		panel_motion_kin(&m, t, &k);
		if (panel_sim_step(&sim, &k, &L)) {
			fprintf(stderr, "%s: the influence matrix became singular at t=%g\n", name, t);
			return HIL_EXIT_RUNTIME;
		}
		double kr = fabs(panel_total_circulation(&sim));
		if (kr > kel)
			kel = kr;
		double cm = cm_sign * L.cm;
		if (T > 0 && t >= tend - 2 * T - 1e-12) {
			complex_re += L.cl * cos(m.omega * t);
			complex_im -= L.cl * sin(m.omega * t);
			cnt++;
			if (k.om * L.mz >= 0)
				ip += fabs(L.mz);
			ia += fabs(L.mz);
		}
		if (i % o.every)
			continue;
		if (o.json)
			printf("%s{\"t\": %.6g, \"cl\": %.6g, \"cm\": %.6g, \"gamma_b\": %.6g, "
			       "\"gamma_wake\": %.6g, \"nw\": %d}",
			       printed ? ", " : "", t, L.cl, cm, L.gamma_b, L.gamma_wake, sim.nw);
		else
			printf("%10.4f %10.5f %10.5f %12.5e %12.5e %6d\n", t, L.cl, cm, L.gamma_b,
			       L.gamma_wake, sim.nw);
		printed++;
	}
	/* summary */
	char summ[512] = "";
	if ((o.kind == PANEL_HEAVE || o.kind == PANEL_PITCH) && cnt > 0) {
		int pitch = o.kind == PANEL_PITCH;
		double amp = pitch ? m.a0 : m.h0 / 0.5;
		/* motion amp sin(wt) = Re(-i amp e^{iwt}) */
		double re = 2 * complex_re / cnt, im = 2 * complex_im / cnt;
		double mr = -im / amp, mi = re / amp; /* divide by -i amp */
		double tr, ti;
		panel_theodorsen_cl(o.k, 2 * pivot - 1, pitch, &tr, &ti);
		snprintf(summ, sizeof summ,
			 "\"cl_amp\": %.6g, \"cl_phase_deg\": %.4g, \"theodorsen_amp\": %.6g, "
			 "\"theodorsen_phase_deg\": %.4g",
			 hypot(mr, mi), atan2(mi, mr) / DEG, hypot(tr, ti), atan2(ti, tr) / DEG);
		if (!o.json)
			printf("first harmonic of CL per unit %s (last 2 periods): %.4f at %.1f deg; "
			       "Theodorsen %.4f at %.1f deg\n",
			       pitch ? "alpha [rad]" : "h/b", hypot(mr, mi), atan2(mi, mr) / DEG,
			       hypot(tr, ti), atan2(ti, tr) / DEG);
	} else if (o.kind == PANEL_IMPULSIVE) {
		double clss, cmss;
		panel_steady(&g, m.alpha_m, &clss, &cmss);
		double s = 2 * (nsteps - 1) * c.dt;
		snprintf(summ, sizeof summ,
			 "\"cl_steady\": %.6g, \"cl_over_steady\": %.6g, \"wagner_jones\": %.6g",
			 clss, sim.last.cl / clss, panel_wagner_jones(s));
		if (!o.json)
			printf("at s = %.2f semichords: CL/CL_steady %.4f, Wagner (R.T. Jones) %.4f; "
			       "steady CL %.4f\n",
			       s, sim.last.cl / clss, panel_wagner_jones(s), clss);
	} else if (o.kind == PANEL_BODYTAIL) {
		snprintf(summ, sizeof summ,
			 "\"apm\": %.4f, \"lag_reading\": \"%s\", \"hinge_lag_deg\": %.2f",
			 ia > 0 ? ip / ia : 0, panel_lag_reading_name[o.reading], m.tail_lag / DEG);
		if (!o.json)
			printf("AP_m over the last two periods: %.3f (lag %g deg read as '%s': the hinge "
			       "lags the body by %.1f deg)\n",
			       ia > 0 ? ip / ia : 0, o.tail_lag_deg, panel_lag_reading_name[o.reading],
			       m.tail_lag / DEG);
	}
	if (o.json)
		printf("], \"kelvin_max\": %.3g, \"merges\": %lu%s%s}\n", kel, sim.merges,
		       summ[0] ? ", " : "", summ);
	else
		printf("Kelvin: max |Gamma_b + sum Gamma_wake| = %.2e; wake %d vortices, %lu merges\n",
		       kel, sim.nw, sim.merges);
	return HIL_EXIT_OK;
}
