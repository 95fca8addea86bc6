/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * config.c - the robot config: YAML (read with libyaml) that selects the
 * plant, its parameters and extensions, the bus and catalog, the loop's
 * mode, rate and seed, and binds DBC signals to plant ports with units.
 *
 * Every binding is checked before the bridge starts: the message and signal
 * exist in the catalog, the port exists in the plant, the units convert,
 * and every signal of a feedback frame has a source.  Errors name the file,
 * line, column and field.
 */
#include "hil.h"
#include "yaml_tree.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct cctx {
	hil_config *c;
	hil_cdiag *d;
} cctx;

static int bad(cctx *x, const ynode *n, const char *fmt, ...)
{
	x->d->line = n ? n->line : 0;
	x->d->col = n ? n->col : 0;
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(x->d->msg, sizeof x->d->msg, fmt, ap);
	va_end(ap);
	return -EINVAL;
}

static int get_str(cctx *x, const ynode *m, const char *key, const char *field, char *out,
		   size_t n, int required)
{
	const ynode *v = ymap_get(m, key);
	if (!v) {
		if (required)
			return bad(x, m, "%s: missing (required)", field);
		return 0;
	}
	if (v->kind != Y_SCALAR)
		return bad(x, v, "%s: expected a single value", field);
	if (strlen(v->value) >= n)
		return bad(x, v, "%s: longer than %zu characters", field, n - 1);
	memcpy(out, v->value, strlen(v->value) + 1);
	return 0;
}

static int get_num(cctx *x, const ynode *m, const char *key, const char *field, double *out,
		   double lo, double hi)
{
	const ynode *v = ymap_get(m, key);
	if (!v)
		return 0;
	char *end;
	if (v->kind != Y_SCALAR)
		return bad(x, v, "%s: expected a number", field);
	double d = strtod(v->value, &end);
	if (end == v->value || *end || !isfinite(d))
		return bad(x, v, "%s: '%s' is not a number", field, v->value);
	if (d < lo || d > hi)
		return bad(x, v, "%s: %g is outside %g..%g", field, d, lo, hi);
	*out = d;
	return 0;
}

static int get_enum(cctx *x, const ynode *m, const char *key, const char *field,
		    const char *const *names, int *out)
{
	const ynode *v = ymap_get(m, key);
	if (!v)
		return 0;
	for (int i = 0; names[i]; i++)
		if (v->kind == Y_SCALAR && !strcmp(v->value, names[i])) {
			*out = i;
			return 0;
		}
	char all[160] = "";
	for (int i = 0; names[i]; i++)
		snprintf(all + strlen(all), sizeof all - strlen(all), "%s%s", i ? ", " : "", names[i]);
	return bad(x, v, "%s: expected one of %s", field, all);
}

/* Keys of map m must be among allowed: a typo is an error, not ignored. */
static int only_keys(cctx *x, const ynode *m, const char *field, const char *const *allowed)
{
	if (!m)
		return 0;
	if (m->kind != Y_MAP)
		return bad(x, m, "%s: expected a map", field);
	for (size_t i = 0; i < m->n; i++) {
		int ok = 0;
		for (int k = 0; allowed[k] && !ok; k++)
			ok = !strcmp(m->keys[i]->value, allowed[k]);
		if (!ok)
			return bad(x, m->keys[i], "%s: unknown field '%s'", field, m->keys[i]->value);
	}
	return 0;
}

/* ------------------------------------------------------------- sections */

static int load_plant(cctx *x, const ynode *root)
{
	static const char *const keys[] = {"model", "variant", "fidelity", "params", NULL};
	const ynode *p = ymap_get(root, "plant");
	if (!p)
		return bad(x, root, "plant: missing (required)");
	int rc = only_keys(x, p, "plant", keys);
	if (!rc)
		rc = get_str(x, p, "model", "plant.model", x->c->plant, sizeof x->c->plant, 1);
	if (!rc)
		rc = get_str(x, p, "variant", "plant.variant", x->c->variant, sizeof x->c->variant, 0);
	char fid[16] = "";
	if (!rc)
		rc = get_str(x, p, "fidelity", "plant.fidelity", fid, sizeof fid, 0);
	if (rc)
		return rc;
	x->c->ops = hil_plant_find(x->c->plant);
	if (!x->c->ops)
		return bad(x, ymap_get(p, "model"), "plant.model: no plant '%s' (manta, fish)", x->c->plant);
	if (strchr(x->c->variant, '/'))
		return bad(x, ymap_get(p, "variant"), "plant.variant: '%s': a robot's letter; the "
			   "hydrodynamics are chosen with plant.fidelity", x->c->variant);
	if (fid[0] && strcmp(fid, "reduced") && strcmp(fid, "panel"))
		return bad(x, ymap_get(p, "fidelity"), "plant.fidelity: '%s': reduced (the default) "
			   "or panel", fid);
	if (!strcmp(fid, "panel")) {
		if (strcmp(x->c->plant, "fish"))
			return bad(x, ymap_get(p, "fidelity"), "plant.fidelity: panel is the fish's "
				   "(the %s has one fidelity)", x->c->plant);
		char v[sizeof x->c->variant + 8];
		snprintf(v, sizeof v, "%s/panel", x->c->variant[0] ? x->c->variant : "D");
		if (strlen(v) >= sizeof x->c->variant)
			return bad(x, ymap_get(p, "variant"), "plant.variant: '%s': too long",
				   x->c->variant);
		memcpy(x->c->variant, v, sizeof x->c->variant);
	}
	const ynode *params = ymap_get(p, "params");
	if (params && params->kind != Y_MAP)
		return bad(x, params, "plant.params: expected a map of NAME: VALUE");
	for (size_t i = 0; params && i < params->n; i++) {
		if (x->c->n_params == HIL_MAX_PARAMS)
			return bad(x, params->keys[i], "plant.params: more than %d", HIL_MAX_PARAMS);
		char field[96];
		snprintf(field, sizeof field, "plant.params.%s", params->keys[i]->value);
		if (strlen(params->keys[i]->value) >= 64)
			return bad(x, params->keys[i], "%s: name too long", field);
		double v = NAN;
		rc = get_num(x, params, params->keys[i]->value, field, &v, -HUGE_VAL, HUGE_VAL);
		if (rc)
			return rc;
		if (x->c->ops->check_param(params->keys[i]->value, v))
			return bad(x, params->keys[i],
				   "plant.params: the %s has no parameter '%s', or %g is outside its range "
				   "(`hil run --params %s` lists them)", x->c->plant, params->keys[i]->value, v,
				   x->c->plant);
		snprintf(x->c->param_name[x->c->n_params], 64, "%s", params->keys[i]->value);
		x->c->param_value[x->c->n_params++] = v;
	}
	return 0;
}

static int load_bus(cctx *x, const ynode *root, const char *dir)
{
	static const char *const keys[] = {"iface", "dbc", NULL};
	const ynode *b = ymap_get(root, "bus");
	char dbc[256] = "";
	if (!b)
		return bad(x, root, "bus: missing (required)");
	int rc = only_keys(x, b, "bus", keys);
	if (!rc)
		rc = get_str(x, b, "iface", "bus.iface", x->c->iface, sizeof x->c->iface, 1);
	if (!rc)
		rc = get_str(x, b, "dbc", "bus.dbc", dbc, sizeof dbc, 1);
	if (rc)
		return rc;
	if (dbc[0] == '/')
		snprintf(x->c->dbc_path, sizeof x->c->dbc_path, "%s", dbc);
	else
		snprintf(x->c->dbc_path, sizeof x->c->dbc_path, "%s/%s", dir, dbc);
	can_diag cd;
	if (can_dbc_load(x->c->dbc_path, &x->c->dbc, &cd)) {
		const ynode *v = ymap_get(b, "dbc");
		if (cd.line > 0)
			return bad(x, v, "bus.dbc: %s:%d:%d: %s", cd.file, cd.line, cd.col, cd.msg);
		return bad(x, v, "bus.dbc: %s: %s", cd.file, cd.msg);
	}
	return 0;
}

static int load_loop(cctx *x, const ynode *root)
{
	static const char *const keys[] = {"mode", "rate_hz", "overrun", "cpu", "seed", "duration_s",
					   "lockstep_timeout_s", "lockstep_spin_us", "wake_spin_us", "miss_budget", NULL};
	static const char *const modes[] = {"realtime", "lockstep", "replay", NULL};
	static const char *const overruns[] = {"skip", "catch_up", NULL};
	const ynode *l = ymap_get(root, "loop");
	hil_config *c = x->c;
	double cpu = -1, seed = 1;
	int mode = 0, ov = 0;
	int rc = only_keys(x, l, "loop", keys);
	if (!rc)
		rc = get_enum(x, l, "mode", "loop.mode", modes, &mode);
	if (!rc)
		rc = get_num(x, l, "rate_hz", "loop.rate_hz", &c->rate_hz, 10, 20000);
	if (!rc)
		rc = get_enum(x, l, "overrun", "loop.overrun", overruns, &ov);
	if (!rc)
		rc = get_num(x, l, "cpu", "loop.cpu", &cpu, -1, 1023);
	if (!rc)
		rc = get_num(x, l, "seed", "loop.seed", &seed, 0, 9007199254740992.0);
	if (!rc)
		rc = get_num(x, l, "duration_s", "loop.duration_s", &c->duration_s, 0, 1e6);
	if (!rc)
		rc = get_num(x, l, "lockstep_timeout_s", "loop.lockstep_timeout_s",
			     &c->lockstep_timeout_s, 0.001, 3600);
	if (!rc)
		rc = get_num(x, l, "lockstep_spin_us", "loop.lockstep_spin_us", &c->lockstep_spin_us, 0, 100000);
	if (!rc)
		rc = get_num(x, l, "wake_spin_us", "loop.wake_spin_us", &c->wake_spin_us, 0, 100000);
	if (!rc && c->wake_spin_us > 0 && c->rate_hz > 0 && c->wake_spin_us >= 1e6 / c->rate_hz)
		rc = bad(x, ymap_get(l, "wake_spin_us"),
			 "loop.wake_spin_us: %g is not less than the tick (%g us at %g Hz): the loop would never sleep",
			 c->wake_spin_us, 1e6 / c->rate_hz, c->rate_hz);
	if (!rc)
		rc = get_num(x, l, "miss_budget", "loop.miss_budget", &c->miss_budget, 0, 1);
	c->mode = (hil_mode)mode;
	c->overrun = (hil_overrun)ov;
	c->cpu = (int)cpu;
	c->seed = (uint64_t)seed;
	return rc;
}

static int load_stale(cctx *x, const ynode *root)
{
	static const char *const keys[] = {"window_ms", "alive_frames", "response", NULL};
	static const char *const resp[] = {"hold", "zero", "coast", "brake", NULL};
	const ynode *s = ymap_get(root, "stale");
	double w = x->c->stale_window_s * 1e3, af = x->c->stale_alive_frames;
	int r = 0;
	int rc = only_keys(x, s, "stale", keys);
	if (!rc)
		rc = get_num(x, s, "window_ms", "stale.window_ms", &w, 1, 60000);
	if (!rc)
		rc = get_num(x, s, "alive_frames", "stale.alive_frames", &af, 2, 1000);
	if (!rc)
		rc = get_enum(x, s, "response", "stale.response", resp, &r);
	x->c->stale_window_s = w * 1e-3;
	x->c->stale_alive_frames = (int)af;
	x->c->stale_resp = (hil_stale_resp)r;
	return rc;
}

/* ------------------------------------------------------------ bindings */

static int find_sig(cctx *x, const can_msgdef *m, const ynode *n, const char *field)
{
	int i = can_msgdef_sig_index(m, n->value);
	if (i < 0)
		return bad(x, n, "%s: message %s has no signal '%s' (`hil dbc list %s`)", field, m->name,
			   n->value, x->c->dbc_path);
	return i;
}

/* SIGNAL: PORT, checking the units convert (direction sig -> port for
 * commands, port -> sig for feedback: both stored as port = sig*scale+off). */
const hil_port hil_bridge_ports[HIL_BP_N] = {
	{"bridge.rejects", ""}, {"bridge.stale", ""}, {"bridge.overruns", ""},
	{"bridge.skipped", ""}, {"bridge.rx", ""}, {"bridge.lockstep_timeouts", ""},
	{"bridge.plant_errors", ""},
};

const char *hil_out_port_name(const hil_plant_ops *ops, int port)
{
	if (port >= 0 && (size_t)port < ops->n_out)
		return ops->out[port].name;
	if (port >= 0 && (size_t)port < ops->n_out + HIL_BP_N)
		return hil_bridge_ports[(size_t)port - ops->n_out].name;
	return "?";
}

/* bridge: a feedback frame, which may carry the bridge's own figures too. */
static int bind_one(cctx *x, const can_msgdef *m, const ynode *sk, const ynode *pv,
		    const hil_port *ports, size_t np, const char *field, hil_bind *b, int bridge)
{
	int s = find_sig(x, m, sk, field);
	if (s < 0)
		return s;
	if (pv->kind != Y_SCALAR)
		return bad(x, pv, "%s.%s: expected a port name", field, sk->value);
	int p = hil_port_index(ports, np, pv->value);
	const hil_port *port = p >= 0 ? &ports[p] : NULL;
	if (p < 0 && bridge && (p = hil_port_index(hil_bridge_ports, HIL_BP_N, pv->value)) >= 0) {
		port = &hil_bridge_ports[p];
		p += (int)np; /* after the plant's outputs */
	}
	if (!port)
		return bad(x, pv, "%s.%s: plant %s has no port '%s' (`hil run --ports %s`%s)", field,
			   sk->value, x->c->plant, pv->value, x->c->plant,
			   bridge ? "; the bridge's own: bridge.rejects, .stale, .overruns, .skipped, .rx, "
				    ".lockstep_timeouts, .plant_errors" : "");
	if (hil_unit_convert(m->sigs[s].unit, port->unit, &b->scale, &b->offset))
		return bad(x, pv, "%s.%s: signal unit '%s' does not convert to port %s's unit '%s'",
			   field, sk->value, m->sigs[s].unit, port->name, port->unit);
	b->sig = s;
	b->port = p;
	return 0;
}

static int msg_of(cctx *x, const ynode *key, const char *field, const can_msgdef **m)
{
	*m = can_dbc_find_name(x->c->dbc, key->value);
	if (!*m)
		return bad(x, key, "%s: no message '%s' in %s", field, key->value, x->c->dbc_path);
	return 0;
}

static int opt_sig(cctx *x, const can_msgdef *m, const ynode *spec, const char *key,
		   const char *field, int *out)
{
	const ynode *v = ymap_get(spec, key);
	*out = -1;
	if (!v)
		return 0;
	if (v->kind != Y_SCALAR)
		return bad(x, v, "%s.%s: expected a signal name", field, key);
	*out = find_sig(x, m, v, field);
	return *out < 0 ? *out : 0;
}

/* A tick signal (the sync's, or the echo in a command) carries the bridge's
 * tick, which wraps at 2^32: it must hold it whole, or lockstep would stop
 * matching once the tick outgrew it (a 16-bit tick after 65 s at 1 kHz). */
static int tick_sig_ok(cctx *x, const can_msgdef *m, int sig, const ynode *spec, const char *field)
{
	if (sig < 0)
		return 0;
	const can_sigdef *g = &m->sigs[sig];
	if (g->len < 32 || g->is_signed || g->valtype != CAN_VAL_INT || g->factor != 1 ||
	    g->offset != 0 || (g->max != 0 && g->max < 4294967295.0))
		return bad(x, ymap_get(spec, "tick"), "%s.tick: %s must be an unsigned integer of 32 "
			   "bits or more, factor 1, offset 0, no maximum below 4294967295 (the tick "
			   "wraps at 2^32)", field, g->name);
	return 0;
}

static int load_commands(cctx *x, const ynode *root)
{
	static const char *const keys[] = {"alive", "tick", "signals", NULL};
	const ynode *cm = ymap_get(root, "commands");
	if (!cm || cm->kind != Y_MAP)
		return bad(x, cm ? cm : root, "commands: expected a map MESSAGE: {signals: ...}");
	for (size_t i = 0; i < cm->n; i++) {
		char field[96];
		hil_rx_msg *r = &x->c->rx[x->c->n_rx];
		snprintf(field, sizeof field, "commands.%s", cm->keys[i]->value);
		if (x->c->n_rx == HIL_MAX_MSGS)
			return bad(x, cm->keys[i], "commands: more than %d messages", HIL_MAX_MSGS);
		const ynode *spec = cm->vals[i];
		int rc = msg_of(x, cm->keys[i], field, &r->msg);
		if (!rc)
			rc = only_keys(x, spec, field, keys);
		if (!rc)
			rc = opt_sig(x, r->msg, spec, "alive", field, &r->alive_sig);
		if (!rc)
			rc = opt_sig(x, r->msg, spec, "tick", field, &r->tick_sig);
		if (!rc)
			rc = tick_sig_ok(x, r->msg, r->tick_sig, spec, field);
		if (rc)
			return rc;
		const ynode *sg = ymap_get(spec, "signals");
		if (!sg || sg->kind != Y_MAP)
			return bad(x, sg ? sg : spec, "%s.signals: expected a map SIGNAL: PORT", field);
		for (size_t k = 0; k < sg->n; k++) {
			if (r->n == HIL_MAX_BIND)
				return bad(x, sg->keys[k], "%s: more than %d signals", field, HIL_MAX_BIND);
			rc = bind_one(x, r->msg, sg->keys[k], sg->vals[k], x->c->ops->in, x->c->ops->n_in,
				      field, &r->b[r->n], 0);
			if (rc)
				return rc;
			r->n++;
		}
		x->c->n_rx++;
	}
	return 0;
}

static int load_consts(cctx *x, const ynode *spec, hil_tx_msg *t, const char *field)
{
	const ynode *cs = ymap_get(spec, "const");
	if (!cs)
		return 0;
	if (cs->kind != Y_MAP)
		return bad(x, cs, "%s.const: expected a map SIGNAL: VALUE", field);
	for (size_t k = 0; k < cs->n; k++) {
		if (t->n_const == HIL_MAX_BIND)
			return bad(x, cs->keys[k], "%s.const: more than %d signals", field, HIL_MAX_BIND);
		int s = find_sig(x, t->msg, cs->keys[k], field);
		if (s < 0)
			return s;
		double v = NAN;
		int rc = get_num(x, cs, cs->keys[k]->value, field, &v, -HUGE_VAL, HUGE_VAL);
		if (rc)
			return rc;
		if (!can_sig_in_range(&t->msg->sigs[s], v))
			return bad(x, cs->vals[k], "%s.const.%s: %g is outside the signal's range", field,
				   cs->keys[k]->value, v);
		t->const_sig[t->n_const] = s;
		t->const_val[t->n_const++] = v;
	}
	return 0;
}

/* Every signal of a feedback frame needs a source: a port, const or alive. */
static int check_sourced(cctx *x, const ynode *at, const hil_tx_msg *t, const char *field)
{
	for (size_t s = 0; s < t->msg->n_sigs; s++) {
		int ok = (int)s == t->alive_sig;
		for (size_t k = 0; k < t->n && !ok; k++)
			ok = t->b[k].sig == (int)s;
		for (size_t k = 0; k < t->n_const && !ok; k++)
			ok = t->const_sig[k] == (int)s;
		if (!ok)
			return bad(x, at, "%s: signal %s has no source (bind it to a port, or give it in const)",
				   field, t->msg->sigs[s].name);
	}
	return 0;
}

static int load_feedback(cctx *x, const ynode *root)
{
	static const char *const keys[] = {"alive", "signals", "const", NULL};
	const ynode *fb = ymap_get(root, "feedback");
	if (!fb || fb->kind != Y_MAP)
		return bad(x, fb ? fb : root, "feedback: expected a map MESSAGE: {signals: ...}");
	for (size_t i = 0; i < fb->n; i++) {
		char field[96];
		hil_tx_msg *t = &x->c->tx[x->c->n_tx];
		snprintf(field, sizeof field, "feedback.%s", fb->keys[i]->value);
		if (x->c->n_tx == HIL_MAX_MSGS)
			return bad(x, fb->keys[i], "feedback: more than %d messages", HIL_MAX_MSGS);
		const ynode *spec = fb->vals[i];
		int rc = msg_of(x, fb->keys[i], field, &t->msg);
		if (!rc)
			rc = only_keys(x, spec, field, keys);
		if (!rc)
			rc = opt_sig(x, t->msg, spec, "alive", field, &t->alive_sig);
		if (!rc)
			rc = load_consts(x, spec, t, field);
		if (rc)
			return rc;
		if (t->msg->cycle_ms <= 0)
			return bad(x, fb->keys[i], "%s: the catalog gives no GenMsgCycleTime for it", field);
		const ynode *sg = ymap_get(spec, "signals");
		for (size_t k = 0; sg && sg->kind == Y_MAP && k < sg->n; k++) {
			if (t->n == HIL_MAX_BIND)
				return bad(x, sg->keys[k], "%s: more than %d signals", field, HIL_MAX_BIND);
			rc = bind_one(x, t->msg, sg->keys[k], sg->vals[k], x->c->ops->out, x->c->ops->n_out,
				      field, &t->b[t->n], 1);
			if (rc)
				return rc;
			t->n++;
		}
		rc = check_sourced(x, fb->keys[i], t, field);
		if (rc)
			return rc;
		x->c->n_tx++;
	}
	return 0;
}

static int load_sync(cctx *x, const ynode *root)
{
	static const char *const keys[] = {"message", "tick", "period", "alive", NULL};
	const ynode *s = ymap_get(root, "sync");
	if (!s)
		return bad(x, root, "sync: missing (required: the frame that carries the plant tick)");
	int rc = only_keys(x, s, "sync", keys);
	const ynode *mn = ymap_get(s, "message");
	if (!rc && (!mn || mn->kind != Y_SCALAR))
		return bad(x, s, "sync.message: missing (required)");
	if (!rc)
		rc = msg_of(x, mn, "sync.message", &x->c->sync_msg);
	if (!rc)
		rc = opt_sig(x, x->c->sync_msg, s, "tick", "sync", &x->c->sync_tick_sig);
	if (!rc)
		rc = opt_sig(x, x->c->sync_msg, s, "period", "sync", &x->c->sync_period_sig);
	if (!rc)
		rc = opt_sig(x, x->c->sync_msg, s, "alive", "sync", &x->c->sync_alive_sig);
	if (!rc && x->c->sync_tick_sig < 0)
		return bad(x, s, "sync.tick: missing (required)");
	if (!rc)
		rc = tick_sig_ok(x, x->c->sync_msg, x->c->sync_tick_sig, s, "sync");
	if (!rc && x->c->sync_msg->cycle_ms <= 0)
		return bad(x, mn, "sync.message: the catalog gives no GenMsgCycleTime for it");
	return rc;
}

/* Cycle times in ticks, and phases spread so that frames do not burst on
 * one tick: the sync frame alone at phase 0, then each frame (shortest cycle
 * first) at the phase whose ticks carry the fewest frames so far.  Frames on
 * the sync's cycle so land between two syncs, and the controller has all of
 * them when PlantSync(N) arrives. */
#define SCHED_SPAN 2000

static int phase_load(const int *load, int span, int period, int phase)
{
	int sum = 0;
	for (int t = phase; t < span; t += period)
		sum += load[t];
	return sum;
}

static int schedule(cctx *x, const ynode *root)
{
	hil_config *c = x->c;
	static int load[SCHED_SPAN];
	double tick_ms = 1e3 / c->rate_hz;
	c->sync_period_ticks = (int)lround(c->sync_msg->cycle_ms / tick_ms);
	if (c->sync_period_ticks < 1 || fabs(c->sync_period_ticks * tick_ms - c->sync_msg->cycle_ms) > 1e-9)
	{
		/* at the rate where it is given, else at the sync's message */
		const ynode *at = ymap_get(ymap_get(root, "loop"), "rate_hz");
		if (!at)
			at = ymap_get(ymap_get(root, "sync"), "message");
		return bad(x, at ? at : root, "loop.rate_hz: the sync cycle %d ms is not a whole number "
			   "of ticks (%g ms at %g Hz)", c->sync_msg->cycle_ms, tick_ms, c->rate_hz);
	}
	int span = 1;
	for (size_t i = 0; i < c->n_tx; i++) {
		hil_tx_msg *t = &c->tx[i];
		t->period_ticks = (int)lround(t->msg->cycle_ms / tick_ms);
		if (t->period_ticks < 1 || fabs(t->period_ticks * tick_ms - t->msg->cycle_ms) > 1e-9)
			return bad(x, ymap_get(ymap_get(root, "feedback"), t->msg->name),
				   "feedback.%s: its cycle of %d ms is not a whole number of ticks "
				   "(%g ms at loop.rate_hz)", t->msg->name, t->msg->cycle_ms, tick_ms);
		if (t->period_ticks > span)
			span = t->period_ticks;
	}
	span = span > SCHED_SPAN ? SCHED_SPAN : span;
	memset(load, 0, sizeof load);
	for (int t = 0; t < span; t += c->sync_period_ticks)
		load[t] += 1000; /* keep the sync's ticks free */
	for (int pass_period = 1; pass_period <= 1000000; pass_period++) {
		int any_longer = 0;
		for (size_t i = 0; i < c->n_tx; i++) {
			hil_tx_msg *t = &c->tx[i];
			if (t->period_ticks > pass_period)
				any_longer = 1;
			if (t->period_ticks != pass_period)
				continue;
			int best = 0, best_load = -1, lim = t->period_ticks < span ? t->period_ticks : span;
			for (int p = 0; p < lim; p++) {
				int l = phase_load(load, span, t->period_ticks, p);
				if (best_load < 0 || l < best_load) {
					best = p;
					best_load = l;
				}
			}
			t->phase_ticks = best;
			for (int k = best; k < span; k += t->period_ticks)
				load[k]++;
		}
		if (!any_longer)
			break;
	}
	return 0;
}

static uint64_t file_hash(const char *path)
{
	uint64_t h = 0xcbf29ce484222325ULL;
	FILE *f = fopen(path, "rb");
	int ch;
	while (f && (ch = fgetc(f)) != EOF) {
		h ^= (unsigned char)ch;
		h *= 0x100000001b3ULL;
	}
	if (f)
		fclose(f);
	return h;
}

static void defaults(hil_config *c)
{
	memset(c, 0, sizeof *c);
	c->rate_hz = 1000;
	c->cpu = -1;
	c->seed = 1;
	c->duration_s = 20;
	c->stale_window_s = 0.05;
	c->stale_alive_frames = 5;
	c->lockstep_timeout_s = 2.0;
	c->miss_budget = 0.05;
	c->state_rate_hz = 100;
	c->sync_tick_sig = c->sync_period_sig = c->sync_alive_sig = -1;
}

int hil_config_load(const char *path, hil_config *c, hil_cdiag *d)
{
	static const char *const keys[] = {"robot", "plant", "bus", "loop", "stale", "record", "sync",
					   "commands", "feedback", NULL};
	cctx x = {c, d};
	ynode *root = NULL;
	ydiag yd;
	char dir[256];
	defaults(c);
	memset(d, 0, sizeof *d);
	snprintf(d->file, sizeof d->file, "%s", path);
	snprintf(c->path, sizeof c->path, "%s", path);
	snprintf(dir, sizeof dir, "%s", path);
	char *slash = strrchr(dir, '/');
	if (slash)
		*slash = 0;
	else
		snprintf(dir, sizeof dir, ".");
	int rc = ytree_load(path, &root, &yd);
	if (rc) {
		d->line = yd.line;
		d->col = yd.col;
		snprintf(d->msg, sizeof d->msg, "%s", yd.msg);
		return rc;
	}
	if (!root || root->kind != Y_MAP) {
		rc = bad(&x, root, "expected a map of sections (robot, plant, bus, loop, ...)");
		goto out;
	}
	rc = only_keys(&x, root, "config", keys);
	if (!rc)
		rc = get_str(&x, root, "robot", "robot", c->robot, sizeof c->robot, 1);
	if (!rc)
		rc = load_plant(&x, root);
	if (!rc)
		rc = load_bus(&x, root, dir);
	if (!rc)
		rc = load_loop(&x, root);
	if (!rc)
		rc = load_stale(&x, root);
	if (!rc) {
		static const char *const rk[] = {"state_rate_hz", NULL};
		const ynode *r = ymap_get(root, "record");
		rc = only_keys(&x, r, "record", rk);
		if (!rc)
			rc = get_num(&x, r, "state_rate_hz", "record.state_rate_hz", &c->state_rate_hz, 0.1, 20000);
		/* state.csv gets a row every state_every ticks: a rate asked for
		 * that is no whole number of ticks would be another rate (the
		 * default of 100 Hz is rounded to the loop's ticks, as before) */
		double ticks;
		if (!rc && ymap_get(r, "state_rate_hz") && !hil_whole_ticks(c->rate_hz, c->state_rate_hz, &ticks))
			rc = bad(&x, ymap_get(r, "state_rate_hz"),
				 "record.state_rate_hz: %g Hz is not a whole number of ticks of loop.rate_hz "
				 "(%g Hz): a row every %.4g ticks", c->state_rate_hz, c->rate_hz, ticks);
	}
	if (!rc)
		rc = load_sync(&x, root);
	if (!rc)
		rc = load_commands(&x, root);
	if (!rc)
		rc = load_feedback(&x, root);
	if (!rc)
		rc = schedule(&x, root);
	c->config_hash = file_hash(path);
out:
	ytree_free(root);
	if (rc)
		hil_config_free(c);
	return rc;
}

void hil_config_free(hil_config *c)
{
	can_dbc_free(c->dbc);
	c->dbc = NULL;
}

const char *hil_mode_name(hil_mode m)
{
	return m == HIL_LOCKSTEP ? "lockstep" : m == HIL_REPLAY ? "replay" : "realtime";
}

int hil_whole_ticks(double loop_hz, double rate_hz, double *ticks)
{
	double t = loop_hz / rate_hz;
	*ticks = t;
	return t >= 1 - 1e-9 && fabs(t - (double)llround(t)) <= 1e-9 * t;
}

int64_t hil_stale_window(const hil_config *c, const hil_rx_msg *r)
{
	double w = c->stale_window_s, cyc = 3e-3 * r->msg->cycle_ms;
	return (int64_t)llround((cyc > w ? cyc : w) * c->rate_hz);
}

/* The mode port of the motor whose voltage port is p, or -1. */
static int mode_port(const hil_config *c, int p)
{
	const char *pre = c->ops->coast_prefix, *mpre = c->ops->mode_prefix;
	const char *name = c->ops->in[p].name;
	if (!pre || !mpre || strncmp(name, pre, strlen(pre)))
		return -1;
	char m[96];
	snprintf(m, sizeof m, "%s%s", mpre, name + strlen(pre));
	return hil_port_index(c->ops->in, c->ops->n_in, m);
}

static int bound_by_command(const hil_config *c, int p)
{
	for (size_t i = 0; i < c->n_rx; i++)
		for (size_t k = 0; k < c->rx[i].n; k++)
			if (c->rx[i].b[k].port == p)
				return 1;
	return 0;
}

void hil_stale_inputs(const hil_config *c, const hil_rx_msg *r, double *u)
{
	if (c->stale_resp == HIL_STALE_HOLD)
		return;
	const char *pre = c->ops->coast_prefix, *mpre = c->ops->mode_prefix;
	for (size_t k = 0; k < r->n; k++) {
		int p = r->b[k].port;
		const char *name = c->ops->in[p].name;
		if (c->stale_resp == HIL_STALE_ZERO) {
			u[p] = 0;
			continue;
		}
		/* coast: the motor's circuit open; brake: shorted (0 V) */
		double mode = c->stale_resp == HIL_STALE_COAST ? 0 : 2;
		if (pre && !strncmp(name, pre, strlen(pre))) {
			u[p] = 0;
			int mp = mode_port(c, p);
			if (mp >= 0)
				u[mp] = mode;
		} else if (mpre && !strncmp(name, mpre, strlen(mpre))) {
			u[p] = mode;
		}
	}
}

void hil_fresh_inputs(const hil_config *c, const hil_rx_msg *r, double *u)
{
	for (size_t k = 0; k < r->n; k++) {
		int mp = mode_port(c, r->b[k].port);
		if (mp >= 0 && !bound_by_command(c, mp))
			u[mp] = 1; /* VOLTAGE again */
	}
}

int hil_realtime_valid(const hil_config *c, const hil_stats *st, char *why, size_t n)
{
	if (why && n)
		why[0] = 0;
	if (c->mode != HIL_REALTIME || !st->ticks)
		return 1;
	double miss = (double)st->overruns / (double)st->ticks;
	if (miss <= c->miss_budget)
		return 1;
	if (why)
		snprintf(why, n, "%llu of %llu ticks missed their deadline (%.1f %%, budget %.1f %%: "
			 "loop.miss_budget), %llu ticks of wall time skipped: the plant fell behind the "
			 "clock the board runs on", (unsigned long long)st->overruns,
			 (unsigned long long)st->ticks, 100 * miss, 100 * c->miss_budget,
			 (unsigned long long)st->skipped_ticks);
	return 0;
}
