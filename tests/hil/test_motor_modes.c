/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * test_motor_modes.c - a motor's driver mode, as the command frames' Mode
 * signal carries it (0 COAST, 1 VOLTAGE, 2 BRAKE), on both plants through
 * their ports: spun up at a voltage, then coasting (the circuit open: no
 * current, the rotor spins down on friction alone) and braking (shorted:
 * the back-EMF drives a current against the rotation) part ways; and the
 * stale responses set the modes: coast opens the circuit, brake shorts it,
 * a fresh command gives a mode port no command binds back to VOLTAGE.
 */
#include "hil.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "../check.h"

static int port(const hil_port *p, size_t n, const char *name)
{
	int i = hil_port_index(p, n, name);
	CHECK(i >= 0, "no port %s", name);
	return i;
}

/* Spin up for 1 s at v, then 0.3 s in mode: the current 10 ms in, the rate at the end. */
static void spin(const hil_plant_ops *ops, const char *motor, double v, double mode, double *i_a,
		 double *rate, double *rate0)
{
	void *pl;
	char err[200], vp[64], mp[64], ip[64], rp[64];
	CHECK(ops->create(&pl, NULL, 1, 0, NULL, NULL, err, sizeof err) == 0, "%s: %s", ops->name, err);
	ops->noise_off(pl);
	double u[HIL_MAX_PORTS], y[HIL_MAX_PORTS];
	ops->inputs0(pl, u);
	snprintf(vp, sizeof vp, "motor_v.%s", motor);
	snprintf(mp, sizeof mp, "motor_mode.%s", motor);
	snprintf(ip, sizeof ip, "motor_i.%s", motor);
	snprintf(rp, sizeof rp, "enc_vel.%s", motor);
	int kv = port(ops->in, ops->n_in, vp), km = port(ops->in, ops->n_in, mp);
	int ki = port(ops->out, ops->n_out, ip), kr = port(ops->out, ops->n_out, rp);
	CHECK(u[km] == 1, "%s at rest: mode %g, want 1 (VOLTAGE)", mp, u[km]);
	u[kv] = v;
	for (int k = 0; k < 1000; k++)
		ops->step(pl, u, 1e-3);
	ops->outputs(pl, y);
	*rate0 = y[kr];
	u[km] = mode; /* the voltage stays commanded: the mode decides */
	for (int k = 0; k < 300; k++) {
		ops->step(pl, u, 1e-3);
		if (k == 9) { /* the current 10 ms in, while the rotor still turns */
			ops->outputs(pl, y);
			*i_a = y[ki];
		}
	}
	ops->outputs(pl, y);
	*rate = y[kr];
	ops->destroy(pl);
}

static void test_plant(const char *plant, const char *motor, double v)
{
	const hil_plant_ops *ops = hil_plant_find(plant);
	CHECK(ops != NULL, "no plant %s", plant);
	if (!ops)
		return;
	double ic, rc, r0, ib, rb, iv, rv;
	spin(ops, motor, v, 0, &ic, &rc, &r0);
	spin(ops, motor, v, 2, &ib, &rb, &r0);
	spin(ops, motor, v, 1, &iv, &rv, &r0);
	CHECK(fabs(r0) > 1, "%s: spun up to %g rad/s only", plant, r0);
	CHECK(ic == 0, "%s coasting: current %g A, want 0 (the circuit open)", plant, ic);
	CHECK(fabs(rc) < fabs(r0) && fabs(rc) > fabs(rb), "%s: coasting %g rad/s must lie between braking "
	      "%g and the start %g", plant, rc, rb, r0);
	CHECK(ib * r0 < 0 && fabs(ib) > 0.01, "%s braking: current %g A, want against the rotation", plant, ib);
	CHECK(fabs(rv - r0) < 0.2 * fabs(r0) && iv * v > 0, "%s at voltage: %g rad/s, %g A", plant, rv, iv);
	printf("ok   %s %s after 1 s at %g V (%.2f rad/s), 0.3 s: coast %.2f rad/s (%g A), brake %.2f rad/s "
	       "(%.3f A), voltage %.2f rad/s\n", plant, motor, v, r0, rc, ic, rb, ib, rv);
}

/* The stale responses on a config's motor ports. */
static void test_stale(const char *cfg)
{
	hil_config c;
	hil_cdiag d;
	CHECK(hil_config_load(cfg, &c, &d) == 0, "%s:%d: %s", d.file, d.line, d.msg);
	const hil_rx_msg *r = NULL;
	for (size_t i = 0; i < c.n_rx && !r; i++)
		for (size_t k = 0; k < c.rx[i].n; k++)
			if (!strncmp(c.ops->in[c.rx[i].b[k].port].name, "motor_v.", 8))
				r = &c.rx[i];
	CHECK(r != NULL, "%s: no command drives a motor", cfg);
	if (!r) {
		hil_config_free(&c);
		return;
	}
	int kv = -1;
	for (size_t k = 0; k < r->n; k++)
		if (!strncmp(c.ops->in[r->b[k].port].name, "motor_v.", 8))
			kv = r->b[k].port;
	char mp[64];
	snprintf(mp, sizeof mp, "motor_mode.%s", c.ops->in[kv].name + 8);
	int km = port(c.ops->in, c.ops->n_in, mp);
	double u[HIL_MAX_PORTS];
	void *pl = NULL;
	char err[200];
	CHECK(c.ops->create(&pl, NULL, 1, 0, NULL, NULL, err, sizeof err) == 0, "%s", err);
	static const struct {
		hil_stale_resp resp;
		double v, mode;
		const char *name;
	} want[] = {{HIL_STALE_COAST, 0, 0, "coast"}, {HIL_STALE_BRAKE, 0, 2, "brake"},
		    {HIL_STALE_HOLD, 5, 1, "hold"}};
	for (size_t w = 0; w < sizeof want / sizeof want[0]; w++) {
		c.ops->inputs0(pl, u);
		u[kv] = 5;
		c.stale_resp = want[w].resp;
		hil_stale_inputs(&c, r, u);
		CHECK(u[kv] == want[w].v && u[km] == want[w].mode, "%s, stale %s: %s = %g, %s = %g", cfg,
		      want[w].name, c.ops->in[kv].name, u[kv], mp, u[km]);
		hil_fresh_inputs(&c, r, u);
		int bound = 0;
		for (size_t i = 0; i < c.n_rx; i++)
			for (size_t k = 0; k < c.rx[i].n; k++)
				bound |= c.rx[i].b[k].port == km;
		CHECK(bound || u[km] == 1, "%s: fresh again after %s, %s = %g (want 1: VOLTAGE)", cfg,
		      want[w].name, mp, u[km]);
	}
	c.ops->destroy(pl);
	printf("ok   %s: stale coast opens %s (mode 0), brake shorts it (2), fresh gives VOLTAGE back\n", cfg,
	       c.ops->in[kv].name + 8);
	hil_config_free(&c);
}

int main(int argc, char **argv)
{
	test_plant("manta", "L1", 12);
	test_plant("fish", "Wheel", 7.4);
	for (int i = 1; i < argc; i++)
		test_stale(argv[i]);
	return check_done("test_motor_modes");
}
