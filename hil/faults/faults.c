/* SPDX-License-Identifier: GPL-3.0-or-later */
/* faults.c - the fault registry, the scenario reader, triggers, the seams'
 * hooks and the expectations' verdicts (faults.h). */
#include "faults.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "yaml_tree.h"

/* ------------------------------------------------------------ registry */

#define P(n, u, d, l, h, w) {n, u, d, l, h, w}
static const hf_kind kinds[] = {
	{"bus.drop", HF_SEAM_BUS, HF_T_MESSAGE, 2,
	 {P("probability", "1", 1, 0, 1, "chance that a matching frame starts a loss"),
	  P("burst", "frames", 1, 1, 100000, "frames lost together, from the first")},
	 "matching frames lost on the bus"},
	{"bus.corrupt", HF_SEAM_BUS, HF_T_MESSAGE, 3,
	 {P("probability", "1", 1, 0, 1, "chance that a matching frame is corrupted"),
	  P("bits", "bits", 1, 0, 64, "data bits flipped, at seeded places within its length"),
	  P("dlc", "bytes", -1, -1, 64, "the length it arrives with (-1: its own)")},
	 "bit flips in the data and a wrong length (DLC)"},
	{"bus.freeze", HF_SEAM_BUS, HF_T_MESSAGE, 0, {{0}},
	 "the last matching frame before the fault repeated: its data and alive counter frozen"},
	{"bus.delay", HF_SEAM_BUS, HF_T_MESSAGE, 3,
	 {P("delay_s", "s", 0.01, 0, 2, "added latency (whole ticks)"),
	  P("jitter_s", "s", 0, 0, 1, "seeded extra latency, 0 .. jitter_s"),
	  P("keep_order", "1", 1, 0, 1, "1: no frame overtakes an earlier one")},
	 "matching frames held back and delivered later"},
	{"bus.reorder", HF_SEAM_BUS, HF_T_MESSAGE, 2,
	 {P("probability", "1", 1, 0, 1, "chance that a matching frame is held for the next one to overtake"),
	  P("hold_s", "s", 0.05, 0.001, 2, "how long a held frame waits for one to overtake it (then it goes late)")},
	 "matching frames swapped in pairs: a frame held until the next matching one has passed it"},
	{"bus.duplicate", HF_SEAM_BUS, HF_T_MESSAGE, 1,
	 {P("probability", "1", 1, 0, 1, "chance that a matching frame comes twice")},
	 "matching frames delivered twice (the copy on the next tick received, the same tick sent)"},
	{"bus.babble", HF_SEAM_BUS, HF_T_ID, 3,
	 {P("rate_hz", "Hz", 1000, 1, 1e6, "frames a second, on the bridge's side of the bus"),
	  P("dlc", "bytes", 8, 0, 8, "their length"),
	  P("byte", "1", 0, 0, 255, "every data byte")},
	 "a flood of one id sent to the board (direction tx)"},
	{"bus.inject", HF_SEAM_BUS, HF_T_ID, 4,
	 {P("count", "frames", 1, 1, 10000, "frames at each activation"),
	  P("dlc", "bytes", 8, 0, 8, "their length"),
	  P("byte", "1", 0, 0, 255, "every data byte"),
	  P("error", "1", 0, 0, 1, "1: error frames (the id is the error class)")},
	 "frames of any id (or error frames) put on the bus at activation (direction tx)"},
	{"bus.bitrate", HF_SEAM_BUS, HF_T_NONE, 2,
	 {P("bitrate", "bit/s", 500000, 10000, 1000000, "the classic CAN bus's bit rate"),
	  P("stuffing", "1", 1, 0, 1, "1: each frame's own stuff bits counted (CRC included)")},
	 "every frame both ways held to what one classic CAN bus carries: in arbitration order "
	 "(lowest id first), each taking its bits (47 + 8 x bytes for an 11-bit id, 67 + 8 x bytes "
	 "for 29, plus stuffing); frames cross in whole ticks, queueing when the bus is full"},
	{"bus.link_down", HF_SEAM_BUS, HF_T_NONE, 0, {{0}},
	 "the bus link down (realtime scenarios): no frame crosses either way; with hil test --iface as "
	 "root the interface itself is taken down (ip link set IF down) and up again, else it is "
	 "emulated"},
	{"sensor.stuck", HF_SEAM_OUTPUTS, HF_T_PORT, 0, {{0}}, "the reading held at its value at activation"},
	{"sensor.bias", HF_SEAM_OUTPUTS, HF_T_PORT, 1,
	 {P("offset", "port", 0, -1e9, 1e9, "added to the reading, in the port's unit")},
	 "a constant offset"},
	{"sensor.drift", HF_SEAM_OUTPUTS, HF_T_PORT, 1,
	 {P("rate", "port/s", 0, -1e9, 1e9, "offset growing from 0 at activation")},
	 "an offset growing at a rate"},
	{"sensor.scale", HF_SEAM_OUTPUTS, HF_T_PORT, 1,
	 {P("factor", "1", 1, -1e3, 1e3, "the reading multiplied")},
	 "a gain error"},
	{"sensor.noise", HF_SEAM_OUTPUTS, HF_T_PORT, 1,
	 {P("sd", "port", 0, 0, 1e9, "standard deviation of seeded white noise added each tick")},
	 "extra noise"},
	{"sensor.quantize", HF_SEAM_OUTPUTS, HF_T_PORT, 1,
	 {P("step", "port", 1, 1e-12, 1e9, "the reading rounded to a multiple of this")},
	 "a coarser resolution"},
	{"sensor.spike", HF_SEAM_OUTPUTS, HF_T_PORT, 2,
	 {P("probability", "1", 0.01, 0, 1, "chance a tick that the reading jumps"),
	  P("magnitude", "port", 1, -1e9, 1e9, "the jump (its sign seeded)")},
	 "single-tick outliers"},
	{"sensor.nan", HF_SEAM_OUTPUTS, HF_T_PORT, 0, {{0}},
	 "the reading is NaN: the frame carrying it is not sent (counted as an encode error)"},
	{"sensor.dropout", HF_SEAM_BUS, HF_T_MESSAGE, 0, {{0}},
	 "the feedback frame not sent (direction tx)"},
	{"actuator.open_circuit", HF_SEAM_INPUTS, HF_T_MOTOR, 0, {{0}},
	 "the motor's driver open: no current flows, the rotor coasts"},
	{"actuator.short", HF_SEAM_INPUTS, HF_T_MOTOR, 0, {{0}},
	 "the motor's windings shorted: it brakes"},
	{"actuator.voltage_limit", HF_SEAM_INPUTS, HF_T_MOTOR, 1,
	 {P("max_v", "V", 6, 0, 1000, "the largest |voltage| the driver gives")},
	 "a supply that sags: the motor's voltage clipped"},
	{"actuator.encoder_loss", HF_SEAM_OUTPUTS, HF_T_MOTOR, 0, {{0}},
	 "the motor's encoder dead: counts frozen, velocity 0"},
	{"actuator.encoder_miscount", HF_SEAM_OUTPUTS, HF_T_MOTOR, 2,
	 {P("lost_frac", "1", 0.1, 0, 1, "share of the counts from activation that are missed"),
	  P("reverse", "1", 0, 0, 1, "1: counts from activation run backwards (swapped A/B)")},
	 "the motor's encoder skips or reverses counts"},
	{"actuator.servo_jam", HF_SEAM_INPUTS, HF_T_SERVO, 0, {{0}},
	 "the servo stuck where it was at activation"},
	{"actuator.servo_slow", HF_SEAM_INPUTS, HF_T_SERVO, 1,
	 {P("rate_radps", "rad/s", 0.5, 1e-3, 100, "the fastest its command may move")},
	 "a weak servo: its command rate-limited"},
	{"actuator.backlash", HF_SEAM_INPUTS, HF_T_SERVO, 1,
	 {P("width_rad", "rad", 0.05, 0, 1, "dead band the command must cross to move it")},
	 "play in the servo's gear"},
	{"plant.param", HF_SEAM_PARAMS, HF_T_PARAM, 1,
	 {P("value", "param", 0, -1e12, 1e12, "the parameter's value while the fault is on (within its range)")},
	 "a plant parameter (hil run --params PLANT) changed during the fault, restored after"},
	{"plant.ramp", HF_SEAM_PARAMS, HF_T_PARAM, 1,
	 {P("rate", "param/s", 0, -1e12, 1e12, "change a second from its value at activation; held at its range's end")},
	 "a plant parameter drifting (wear, fouling); it keeps its last value when the fault ends"},
	{"actuator.locked_rotor", HF_SEAM_PARAMS, HF_T_MOTOR, 0, {{0}},
	 "the motor's rotor held (a seized gearbox; the fish: its wheel against the body): no motion, "
	 "no back-EMF, the stall current"},
	{"plant.fin_damage", HF_SEAM_PARAMS, HF_T_SIDE, 1,
	 {P("area_lost", "1", 0.3, 0, 1, "share of the film's area lost, along its whole span")},
	 "the manta's pectoral fin on one side (side: L or R) torn: its normal force falls with its area"},
	{"plant.hinge_stuck", HF_SEAM_PARAMS, HF_T_HINGE, 0, {{0}},
	 "the fish's tail hinge (hinge: tail1 or tail2) seized at its angle at activation"},
	{"plant.hinge_broken", HF_SEAM_PARAMS, HF_T_HINGE, 0, {{0}},
	 "the fish's tail hinge's stop broken: it swings free to 80 deg, against the body"},
	{"plant.bearing_friction", HF_SEAM_PARAMS, HF_T_NONE, 2,
	 {P("viscous_nms", "N m s/rad", 1e-4, 0, 1, "viscous friction added to the bearing's own"),
	  P("coulomb_nm", "N m", 0.002, 0, 1, "dry friction torque")},
	 "the fish's wheel bearing damaged: friction against the wheel's rate"},
	{"plant.current", HF_SEAM_PARAMS, HF_T_NONE, 5,
	 {P("n_mps", "m/s", 0.1, -5, 5, "the steady current, north"),
	  P("e_mps", "m/s", 0, -5, 5, "east"),
	  P("d_mps", "m/s", 0, -5, 5, "down"),
	  P("gust_mps", "m/s", 0, 0, 2, "gusts: standard deviation of a seeded first-order (Gauss-Markov) "
					 "variation of the north and east components"),
	  P("gust_tau_s", "s", 2, 0.01, 100, "the gusts' correlation time")},
	 "a water current (world frame NED; the fish: horizontal, its reduced fidelity): the fluid forces "
	 "see the flow relative to the robot (the manta's fins, body drag and tail; the fish's links)"},
	{"plant.leak", HF_SEAM_PARAMS, HF_T_NONE, 1,
	 {P("rate", "1/s", 0.005, 0, 0.05, "buoyancy lost a second, as a share of the weight (buoyancy.excess falls)")},
	 "the manta's hull takes on water: net buoyancy lost at a rate, down to buoyancy.excess's range end"},
};
#undef P

const hf_kind *hf_kinds(size_t *n)
{
	*n = sizeof kinds / sizeof kinds[0];
	return kinds;
}

const hf_kind *hf_kind_find(const char *name)
{
	for (size_t i = 0; i < sizeof kinds / sizeof kinds[0]; i++)
		if (!strcmp(kinds[i].name, name))
			return &kinds[i];
	return NULL;
}

static const char *target_key(hf_target t)
{
	static const char *const k[] = {"message", "id", "port", "motor", "servo", "param", "(none)",
					"side", "hinge"};
	return k[t];
}

void hf_list(FILE *f)
{
	size_t n;
	const hf_kind *k = hf_kinds(&n);
	static const char *const seam[] = {"bus", "outputs", "inputs", "params"};
	fprintf(f, "fault kinds (scenario faults[].kind; params: {NAME: VALUE}):\n");
	for (size_t i = 0; i < n; i++) {
		fprintf(f, "  %-24s %s seam, aimed by %s: %s\n", k[i].name, seam[k[i].seam],
			target_key(k[i].target), k[i].what);
		for (size_t j = 0; j < k[i].n_params; j++)
			fprintf(f, "      %-12s [%s] default %g, range %g..%g: %s\n", k[i].p[j].name,
				k[i].p[j].unit, k[i].p[j].def, k[i].p[j].lo, k[i].p[j].hi, k[i].p[j].what);
	}
	fprintf(f, "bus faults take direction rx (board -> bridge) or tx (bridge -> board) and\n"
		   "message: NAME, id: 0xID or message: all; triggers: at_s, at_tick, when: PREDICATE,\n"
		   "after_frames: {message: NAME, count: N}, random_at_s: [FROM, TO] (seeded); with\n"
		   "duration_s, repeat and every_s.  Expectations: within_s + after + that, always,\n"
		   "never, eventually (hil test --help).\n");
}

/* ---------------------------------------------------------------- rng */

static uint64_t rng_next(uint64_t *s)
{
	uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
	z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
	z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
	return z ^ (z >> 31);
}

static double rng_u(uint64_t *s)
{
	return (double)(rng_next(s) >> 11) * (1.0 / 9007199254740992.0);
}

static double rng_gauss(uint64_t *s)
{
	double u = rng_u(s), v = rng_u(s);
	if (u < 1e-300)
		u = 1e-300;
	return sqrt(-2.0 * log(u)) * cos(6.283185307179586 * v);
}

/* ---------------------------------------------------------- diagnostics */

void hf_diag_print(const hf_diag *d, FILE *f)
{
	fprintf(f, "%s", d->file);
	if (d->line > 0)
		fprintf(f, ":%d", d->line);
	if (d->col > 0)
		fprintf(f, ":%d", d->col);
	fprintf(f, ": error: ");
	if (d->field[0])
		fprintf(f, "%s: ", d->field);
	fprintf(f, "%s\n", d->msg);
}

static int bad(hf_diag *d, const ynode *n, const char *field, const char *fmt, ...)
{
	if (n)
		d->line = n->line, d->col = n->col;
	snprintf(d->field, sizeof d->field, "%s", field ? field : "");
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(d->msg, sizeof d->msg, fmt, ap);
	va_end(ap);
	return -EINVAL;
}

static int scalar(hf_diag *d, const ynode *n, const char *field, const char **out)
{
	*out = "";
	if (!n || n->kind != Y_SCALAR)
		return bad(d, n, field, "expected a single value");
	*out = n->value;
	return 0;
}

static int number(hf_diag *d, const ynode *n, const char *field, double lo, double hi, double *out)
{
	const char *v;
	if (scalar(d, n, field, &v))
		return -EINVAL;
	char *end;
	errno = 0;
	double x = strtod(v, &end);
	if (end == v || *end || errno || !isfinite(x))
		return bad(d, n, field, "expected a number, got '%s'", v);
	if (x < lo || x > hi)
		return bad(d, n, field, "%g is outside %g..%g", x, lo, hi);
	*out = x;
	return 0;
}

static int check_keys(hf_diag *d, const ynode *m, const char *where, const char *const *keys)
{
	for (size_t i = 0; i < m->n; i++) {
		const char *k = m->keys[i]->value ? m->keys[i]->value : "";
		int ok = 0;
		for (size_t j = 0; keys[j] && !ok; j++)
			ok = !strcmp(k, keys[j]);
		if (!ok) {
			char list[400] = "";
			for (size_t j = 0; keys[j]; j++)
				snprintf(list + strlen(list), sizeof list - strlen(list), "%s%s", j ? ", " : "",
					 keys[j]);
			return bad(d, m->keys[i], where, "unknown key '%s' (known: %s)", k, list);
		}
	}
	return 0;
}

/* ----------------------------------------------------------- predicates */

enum { OP_CONST = 0, OP_SLOT, OP_PENDING, OP_NEG, OP_ABS, OP_ADD, OP_SUB, OP_LT, OP_LE, OP_GT,
       OP_GE, OP_EQ, OP_NE, OP_AND, OP_OR, OP_NOT };

typedef struct pctx {
	hf_scenario *s;
	const char *txt;
	size_t pos;
	hf_pred *p;
	char pend[8][64];   /* names resolved only against the other side of a comparison */
	size_t n_pend;
	char err[200];
	size_t err_pos;
} pctx;

static void skip_ws(pctx *x)
{
	while (x->txt[x->pos] == ' ' || x->txt[x->pos] == '\t')
		x->pos++;
}

static int perr(pctx *x, const char *fmt, ...)
{
	if (!x->err[0]) {
		va_list ap;
		va_start(ap, fmt);
		vsnprintf(x->err, sizeof x->err, fmt, ap);
		va_end(ap);
		x->err_pos = x->pos;
	}
	return -1;
}

static int emit(pctx *x, int op, int slot, double v)
{
	if (x->p->n == HF_MAX_NODES)
		return perr(x, "too long (at most %d terms)", HF_MAX_NODES);
	x->p->node[x->p->n++] = (hf_node){op, slot, v};
	return 0;
}

static int word_is(pctx *x, const char *w)
{
	size_t l = strlen(w);
	return !strncmp(x->txt + x->pos, w, l) && !isalnum((unsigned char)x->txt[x->pos + l]) &&
	       x->txt[x->pos + l] != '_' && x->txt[x->pos + l] != '.';
}

/* The slot of a name: a port (as sent, true., input), t, or MSG.SIG. */
static int name_slot(hf_scenario *s, const char *name)
{
	const hil_plant_ops *ops = s->c->ops;
	if (!strcmp(name, "t"))
		return (int)(2 * s->n_out + s->n_in);
	if (!strncmp(name, "true.", 5)) {
		int k = hil_port_index(ops->out, ops->n_out, name + 5);
		return k >= 0 ? (int)s->n_out + k : -1;
	}
	int k = hil_port_index(ops->out, ops->n_out, name);
	if (k >= 0)
		return k;
	k = hil_port_index(ops->in, ops->n_in, name);
	if (k >= 0)
		return (int)(2 * s->n_out) + k;
	const char *dot = strchr(name, '.');
	if (!dot || !s->c->dbc)
		return -1;
	char mname[128];
	snprintf(mname, sizeof mname, "%.*s", (int)(dot - name), name);
	const can_msgdef *m = can_dbc_find_name(s->c->dbc, mname);
	if (!m)
		return -1;
	for (size_t i = 0; i < m->n_sigs; i++) {
		if (strcmp(m->sigs[i].name, dot + 1))
			continue;
		for (size_t j = 0; j < s->n_sigs; j++)
			if (s->sig[j].msg == m && s->sig[j].sig == (int)i)
				return (int)(2 * s->n_out + s->n_in + 1 + j);
		if (s->n_sigs == HF_MAX_SIGS)
			return -2;
		s->sig[s->n_sigs] = (hf_sig){m, (int)i, NAN};
		return (int)(2 * s->n_out + s->n_in + 1 + s->n_sigs++);
	}
	return -1;
}

static const can_sigdef *slot_sig(const hf_scenario *s, int slot)
{
	int b = (int)(2 * s->n_out + s->n_in + 1);
	if (slot < b || slot >= b + (int)s->n_sigs)
		return NULL;
	const hf_sig *g = &s->sig[slot - b];
	return &g->msg->sigs[g->sig];
}

static int p_or(pctx *x);
static int p_sum(pctx *x);

static int p_atom(pctx *x)
{
	skip_ws(x);
	const char *t = x->txt + x->pos;
	if (*t == '(') {
		x->pos++;
		if (p_or(x))
			return -1;
		skip_ws(x);
		if (x->txt[x->pos] != ')')
			return perr(x, "expected ')'");
		x->pos++;
		return 0;
	}
	if (*t == '-') {
		x->pos++;
		if (p_atom(x))
			return -1;
		return emit(x, OP_NEG, 0, 0);
	}
	if (word_is(x, "abs")) {
		x->pos += 3;
		skip_ws(x);
		if (x->txt[x->pos] != '(')
			return perr(x, "expected '(' after abs");
		x->pos++;
		if (p_sum(x))
			return -1;
		skip_ws(x);
		if (x->txt[x->pos] != ')')
			return perr(x, "expected ')'");
		x->pos++;
		return emit(x, OP_ABS, 0, 0);
	}
	if (isdigit((unsigned char)*t) || (*t == '.' && isdigit((unsigned char)t[1]))) {
		char *end;
		double v = strtod(t, &end);
		if (!isfinite(v))
			return perr(x, "not a finite number");
		x->pos += (size_t)(end - t);
		return emit(x, OP_CONST, 0, v);
	}
	if (isalpha((unsigned char)*t) || *t == '_') {
		size_t l = 0;
		while (isalnum((unsigned char)t[l]) || t[l] == '_' || t[l] == '.')
			l++;
		char name[128];
		if (l >= sizeof name)
			return perr(x, "name too long");
		memcpy(name, t, l);
		name[l] = 0;
		int slot = name_slot(x->s, name);
		if (slot == -2)
			return perr(x, "more than %d signals in one scenario", HF_MAX_SIGS);
		if (slot >= 0) {
			x->pos += l;
			return emit(x, OP_SLOT, slot, 0);
		}
		if (x->n_pend == 8)
			return perr(x, "too many names to resolve");
		snprintf(x->pend[x->n_pend], sizeof x->pend[0], "%.63s", name);
		int r = emit(x, OP_PENDING, (int)x->n_pend++, (double)x->pos);
		x->pos += l;
		return r;
	}
	return perr(x, *t ? "unexpected '%c'" : "unexpected end", *t);
}

static int p_sum(pctx *x)
{
	if (p_atom(x))
		return -1;
	for (;;) {
		skip_ws(x);
		char c = x->txt[x->pos];
		if (c != '+' && c != '-')
			return 0;
		x->pos++;
		if (p_atom(x))
			return -1;
		if (emit(x, c == '+' ? OP_ADD : OP_SUB, 0, 0))
			return -1;
	}
}

/* A name on one side that is a value of the signal on the other ("SAFE"). */
static int resolve_value(pctx *x, size_t a0, size_t a1, size_t b0, size_t b1)
{
	hf_node *n = x->p->node;
	for (int side = 0; side < 2; side++) {
		size_t p0 = side ? b0 : a0, p1 = side ? b1 : a1, q0 = side ? a0 : b0, q1 = side ? a1 : b1;
		if (p1 - p0 != 1 || n[p0].op != OP_PENDING)
			continue;
		const char *name = x->pend[n[p0].slot];
		const can_sigdef *g = q1 - q0 == 1 && n[q0].op == OP_SLOT ? slot_sig(x->s, n[q0].slot) : NULL;
		for (size_t k = 0; g && k < g->n_vals; k++)
			if (!strcmp(g->vals[k].desc, name)) {
				n[p0] = (hf_node){OP_CONST, 0, (double)g->vals[k].value};
				break;
			}
	}
	return 0;
}

static int p_cmp(pctx *x)
{
	skip_ws(x);
	if (word_is(x, "not")) {
		x->pos += 3;
		if (p_cmp(x))
			return -1;
		return emit(x, OP_NOT, 0, 0);
	}
	/* a parenthesised boolean: look for a comparison after it */
	size_t a0 = x->p->n;
	if (p_sum(x))
		return -1;
	size_t a1 = x->p->n;
	skip_ws(x);
	const char *t = x->txt + x->pos;
	int op = -1;
	size_t l = 0;
	if (t[0] == '<' && t[1] == '=')
		op = OP_LE, l = 2;
	else if (t[0] == '>' && t[1] == '=')
		op = OP_GE, l = 2;
	else if (t[0] == '=' && t[1] == '=')
		op = OP_EQ, l = 2;
	else if (t[0] == '!' && t[1] == '=')
		op = OP_NE, l = 2;
	else if (t[0] == '<')
		op = OP_LT, l = 1;
	else if (t[0] == '>')
		op = OP_GT, l = 1;
	if (op < 0)   /* a number, or a condition in parentheses: types() tells */
		return 0;
	x->pos += l;
	if (p_sum(x))
		return -1;
	return resolve_value(x, a0, a1, a1, x->p->n) || emit(x, op, 0, 0);
}

static int p_and(pctx *x)
{
	if (p_cmp(x))
		return -1;
	for (;;) {
		skip_ws(x);
		if (!word_is(x, "and"))
			return 0;
		x->pos += 3;
		if (p_cmp(x) || emit(x, OP_AND, 0, 0))
			return -1;
	}
}

static int p_or(pctx *x)
{
	if (p_and(x))
		return -1;
	for (;;) {
		skip_ws(x);
		if (!word_is(x, "or"))
			return 0;
		x->pos += 2;
		if (p_and(x) || emit(x, OP_OR, 0, 0))
			return -1;
	}
}

/* What is wrong with the types of p (numbers where conditions are wanted,
 * or the other way round), or NULL. */
static const char *types(const hf_pred *p)
{
	int st[HF_MAX_NODES], sp = 0;   /* 0 a number, 1 a condition */
	for (size_t i = 0; i < p->n; i++) {
		int op = p->node[i].op;
		if (op == OP_CONST || op == OP_SLOT || op == OP_PENDING) {
			st[sp++] = 0;
		} else if (op == OP_NEG || op == OP_ABS) {
			if (st[sp - 1])
				return "a condition where a number is wanted (- or abs of a comparison)";
		} else if (op == OP_ADD || op == OP_SUB || (op >= OP_LT && op <= OP_NE)) {
			if (st[sp - 1] || st[sp - 2])
				return op <= OP_SUB ? "a condition where a number is wanted (+ or -)"
						    : "a condition compared with something: compare numbers";
			sp--;
			st[sp - 1] = op >= OP_LT;
		} else if (op == OP_AND || op == OP_OR) {
			if (!st[sp - 1] || !st[sp - 2])
				return "and/or join conditions: compare the number (< <= > >= == !=)";
			sp--;
		} else if (op == OP_NOT && !st[sp - 1]) {
			return "not takes a condition: compare the number (< <= > >= == !=)";
		}
	}
	return sp == 1 && st[0] ? NULL : "a number, not a condition: compare it (< <= > >= == !=)";
}

/* Compile the scalar n into p; errors at the scalar's column plus the offset. */
static int compile(hf_scenario *s, hf_pred *p, const ynode *n, const char *field, hf_diag *d)
{
	const char *txt;
	if (scalar(d, n, field, &txt))
		return -EINVAL;
	pctx x = {.s = s, .txt = txt, .p = p};
	memset(p, 0, sizeof *p);
	snprintf(p->text, sizeof p->text, "%s", txt);
	int rc = p_or(&x);
	skip_ws(&x);
	if (!rc && x.txt[x.pos])
		rc = perr(&x, "unexpected '%s'", x.txt + x.pos);
	for (size_t i = 0; !rc && i < p->n; i++)
		if (p->node[i].op == OP_PENDING) {
			x.pos = (size_t)p->node[i].v;
			rc = perr(&x, "'%s' is not a port, a signal (MESSAGE.SIGNAL), t, or a value name of the "
				      "signal it is compared with", x.pend[p->node[i].slot]);
		}
	if (!rc && types(p))
		rc = perr(&x, "%s", types(p));
	if (rc) {
		bad(d, n, field, "%s (at character %zu of \"%s\")", x.err, x.err_pos + 1, txt);
		d->col = n->col + (int)x.err_pos;
		return -EINVAL;
	}
	return 0;
}

typedef struct pval {
	double v;   /* a number, or a condition's margin */
	int t;      /* 2 number, 1 true, 0 false, -1 unknown */
} pval;

/* Evaluate: 1 true, 0 false, -1 unknown; *margin: how far from switching. */
static int eval(const hf_scenario *s, const hf_pred *p, double *margin)
{
	pval st[HF_MAX_NODES];
	int sp = 0;
	for (size_t i = 0; i < p->n; i++) {
		const hf_node *n = &p->node[i];
		switch (n->op) {
		case OP_CONST: st[sp++] = (pval){n->v, 2}; break;
		case OP_SLOT: st[sp++] = (pval){s->slot[n->slot], 2}; break;
		case OP_NEG: st[sp - 1].v = -st[sp - 1].v; break;
		case OP_ABS: st[sp - 1].v = fabs(st[sp - 1].v); break;
		case OP_ADD: sp--, st[sp - 1].v += st[sp].v; break;
		case OP_SUB: sp--, st[sp - 1].v -= st[sp].v; break;
		case OP_NOT:
			if (st[sp - 1].t >= 0)
				st[sp - 1].t = !st[sp - 1].t;
			st[sp - 1].v = -st[sp - 1].v;
			break;
		case OP_AND:
		case OP_OR: {
			pval b = st[--sp], a = st[sp - 1];
			pval r;
			if (n->op == OP_AND) {
				r.t = (a.t == 0 || b.t == 0) ? 0 : (a.t < 0 || b.t < 0) ? -1 : 1;
				r.v = fmin(a.v, b.v);
			} else {
				r.t = (a.t == 1 || b.t == 1) ? 1 : (a.t < 0 || b.t < 0) ? -1 : 0;
				r.v = fmax(a.v, b.v);
			}
			st[sp - 1] = r;
			break;
		}
		default: {   /* comparisons */
			double b = st[--sp].v, a = st[sp - 1].v, m;
			int t;
			switch (n->op) {
			case OP_LT: m = b - a, t = a < b; break;
			case OP_LE: m = b - a, t = a <= b; break;
			case OP_GT: m = a - b, t = a > b; break;
			case OP_GE: m = a - b, t = a >= b; break;
			case OP_EQ: m = -fabs(a - b), t = a == b; break;
			default: m = fabs(a - b), t = a != b; break;
			}
			st[sp - 1] = isnan(a) || isnan(b) ? (pval){NAN, -1} : (pval){m, t};
		}
		}
	}
	*margin = sp ? st[0].v : NAN;
	return sp ? st[0].t : -1;
}

/* -------------------------------------------------------------- reading */

static int read_scenario_map(hf_scenario *s, const ynode *m, hf_diag *d)
{
	static const char *const keys[] = {"name", "config", "schedule", "mode", "duration_s", "seed",
					   "miss_budget", NULL};
	if (m->kind != Y_MAP)
		return bad(d, m, "scenario", "expected a map (name, config, schedule, mode, duration_s, seed)");
	if (check_keys(d, m, "scenario", keys))
		return -EINVAL;
	const ynode *n;
	const char *v;
	if ((n = ymap_get(m, "name"))) {
		if (scalar(d, n, "scenario.name", &v))
			return -EINVAL;
		snprintf(s->name, sizeof s->name, "%s", v);
	}
	if (!(n = ymap_get(m, "config")))
		return bad(d, m, "scenario.config", "missing: the robot config (configs/manta.yaml)");
	if (scalar(d, n, "scenario.config", &v))
		return -EINVAL;
	snprintf(s->config_path, sizeof s->config_path, "%s%s%s", v[0] == '/' ? "" : s->dir,
		 v[0] == '/' ? "" : "/", v);
	if ((n = ymap_get(m, "schedule"))) {
		if (scalar(d, n, "scenario.schedule", &v))
			return -EINVAL;
		snprintf(s->schedule_path, sizeof s->schedule_path, "%s%s%s", v[0] == '/' ? "" : s->dir,
			 v[0] == '/' ? "" : "/", v);
	}
	if ((n = ymap_get(m, "mode"))) {
		if (scalar(d, n, "scenario.mode", &v))
			return -EINVAL;
		if (!strcmp(v, "lockstep"))
			s->mode = HIL_LOCKSTEP;
		else if (!strcmp(v, "realtime"))
			s->mode = HIL_REALTIME;
		else
			return bad(d, n, "scenario.mode", "expected lockstep or realtime, got '%s'", v);
		s->mode_set = 1;
	}
	if ((n = ymap_get(m, "duration_s")) && number(d, n, "scenario.duration_s", 1e-3, 86400, &s->duration_s))
		return -EINVAL;
	if ((n = ymap_get(m, "seed"))) {
		double x;
		if (number(d, n, "scenario.seed", 0, 9007199254740992.0, &x))
			return -EINVAL;
		if (x != floor(x))
			return bad(d, n, "scenario.seed", "expected a whole number");
		s->seed = (uint64_t)x, s->seed_set = 1;
	}
	if ((n = ymap_get(m, "miss_budget"))) {
		if (number(d, n, "scenario.miss_budget", 0, 1, &s->miss_budget))
			return -EINVAL;
		s->budget_set = 1;
	}
	return 0;
}

/* ---------------------------------------------------------------- --set */

static ynode *ynew(ynode_kind k, const ynode *at)
{
	ynode *n = calloc(1, sizeof *n);
	if (n) {
		n->kind = k;
		n->line = at ? at->line : 0, n->col = at ? at->col : 0;
	}
	return n;
}

/* Append key: val to map m (both owned by it from here). */
static int ymap_add(ynode *m, ynode *key, ynode *val)
{
	ynode **k = realloc(m->keys, (m->n + 1) * sizeof *k);
	if (!k)
		return -ENOMEM;
	m->keys = k;
	ynode **v = realloc(m->vals, (m->n + 1) * sizeof *v);
	if (!v)
		return -ENOMEM;
	m->vals = v;
	m->keys[m->n] = key, m->vals[m->n] = val, m->n++;
	return 0;
}

/* One PATH=VALUE on the tree: map keys by name, list elements by index
 * (the list's length appends one) or, in faults and expect, by their name;
 * the last key's value replaced by (or added as) the scalar VALUE. */
static int tree_set(ynode *root, const char *set, char *err, size_t errn)
{
	const char *eq = strchr(set, '=');
	if (!eq || eq == set) {
		snprintf(err, errn, "expected PATH=VALUE (scenario.seed=3, faults.NAME.params.probability=0.5)");
		return -EINVAL;
	}
	char path[256];
	if ((size_t)(eq - set) >= sizeof path) {
		snprintf(err, errn, "the path is too long");
		return -EINVAL;
	}
	snprintf(path, sizeof path, "%.*s", (int)(eq - set), set);
	if (path[0] == '.' || path[strlen(path) - 1] == '.' || strstr(path, "..")) {
		snprintf(err, errn, "an empty key in the path (a leading, trailing or doubled '.')");
		return -EINVAL;
	}
	if (!root || root->kind != Y_MAP) {
		snprintf(err, errn, "the scenario is not a map");
		return -EINVAL;
	}
	ynode *cur = root;
	char *save = NULL;
	for (char *seg = strtok_r(path, ".", &save); seg; seg = strtok_r(NULL, ".", &save)) {
		int last = save == NULL || *save == 0;
		if (cur->kind == Y_SEQ) {
			long ix = strspn(seg, "0123456789") == strlen(seg) && strlen(seg) < 7 ? atol(seg) : -1;
			ynode *hit = NULL;
			if (ix < 0) {   /* a named fault or expectation */
				for (size_t i = 0; i < cur->n && !hit; i++) {
					const ynode *nm = cur->vals[i]->kind == Y_MAP ? ymap_get(cur->vals[i], "name") : NULL;
					if (nm && nm->kind == Y_SCALAR && nm->value && !strcmp(nm->value, seg))
						hit = cur->vals[i];
				}
				if (!hit) {
					snprintf(err, errn, "no element named '%s'", seg);
					return -ENOENT;
				}
			} else if (ix >= 0 && (size_t)ix < cur->n) {
				hit = cur->vals[ix];
			} else if ((size_t)ix == cur->n) {   /* one more */
				ynode **v = realloc(cur->vals, (cur->n + 1) * sizeof *v);
				if (!v || !(hit = ynew(Y_MAP, cur)))
					return -ENOMEM;
				cur->vals = v, cur->vals[cur->n++] = hit;
			} else {
				snprintf(err, errn, "no element %ld (the list has %zu)", ix, cur->n);
				return -ENOENT;
			}
			if (last) {
				snprintf(err, errn, "'%s' is a list element: give one of its keys", seg);
				return -EINVAL;
			}
			cur = hit;
			continue;
		}
		if (cur->kind != Y_MAP) {
			snprintf(err, errn, "'%s': its parent is a value, not a map", seg);
			return -EINVAL;
		}
		ynode *child = NULL;
		size_t at = 0;
		for (size_t i = 0; i < cur->n && !child; i++)
			if (cur->keys[i]->value && !strcmp(cur->keys[i]->value, seg))
				child = cur->vals[i], at = i;
		if (last) {
			ynode *v = ynew(Y_SCALAR, child ? child : cur);
			if (!v || !(v->value = strdup(eq + 1))) {
				free(v);
				return -ENOMEM;
			}
			if (child) {
				ytree_free(child);
				cur->vals[at] = v;
				return 0;
			}
			ynode *k = ynew(Y_SCALAR, cur);
			if (!k || !(k->value = strdup(seg))) {
				free(k);
				ytree_free(v);
				return -ENOMEM;
			}
			return ymap_add(cur, k, v);
		}
		if (!child) {   /* a map on the way: made */
			int list = cur == root && (!strcmp(seg, "faults") || !strcmp(seg, "expect"));
			ynode *k = ynew(Y_SCALAR, cur), *v = ynew(list ? Y_SEQ : Y_MAP, cur);
			if (!k || !v || !(k->value = strdup(seg)) || ymap_add(cur, k, v)) {
				ytree_free(k);
				ytree_free(v);
				return -ENOMEM;
			}
			child = v;
		}
		cur = child;
	}
	return 0;
}

int hf_scenario_read(const char *path, hf_scenario *s, hf_diag *d)
{
	return hf_scenario_read_set(path, NULL, 0, s, d);
}

int hf_scenario_read_set(const char *path, const char *const *sets, size_t n_sets, hf_scenario *s,
			 hf_diag *d)
{
	memset(d, 0, sizeof *d);
	snprintf(d->file, sizeof d->file, "%s", path);
	memset(s, 0, sizeof *s);
	snprintf(s->path, sizeof s->path, "%s", path);
	snprintf(s->dir, sizeof s->dir, "%s", path);
	char *slash = strrchr(s->dir, '/');
	if (slash)
		*slash = 0;
	else
		snprintf(s->dir, sizeof s->dir, ".");
	const char *base = slash ? strrchr(path, '/') + 1 : path;
	snprintf(s->name, sizeof s->name, "%.*s", (int)(strcspn(base, ".")), base);
	s->mode = HIL_LOCKSTEP;
	ynode *root = NULL;
	ydiag yd;
	int rc = ytree_load(path, &root, &yd);
	if (rc) {
		d->line = yd.line, d->col = yd.col;
		snprintf(d->msg, sizeof d->msg, "%s", yd.msg[0] ? yd.msg : strerror(-rc));
		return rc;
	}
	for (size_t i = 0; i < n_sets; i++) {
		char err[160];
		if (!root && !(root = ynew(Y_MAP, NULL)))
			return -ENOMEM;
		if ((rc = tree_set(root, sets[i], err, sizeof err))) {
			d->line = d->col = 0;
			snprintf(d->msg, sizeof d->msg, "--set %.80s: %s", sets[i], err);
			ytree_free(root);
			return rc;
		}
	}
	static const char *const keys[] = {"scenario", "faults", "expect", NULL};
	const ynode *n;
	if (!root || root->kind != Y_MAP)
		rc = bad(d, root, "", "expected a map with scenario, faults and expect");
	else if (check_keys(d, root, "", keys))
		rc = -EINVAL;
	else if (!(n = ymap_get(root, "scenario")))
		rc = bad(d, root, "scenario", "missing: the scenario's config, mode, duration and seed");
	else
		rc = read_scenario_map(s, n, d);
	/* faults and expectations are read against the config (hf_scenario_bind):
	 * the tree is kept until then */
	if (rc) {
		ytree_free(root);
		return rc;
	}
	s->tree = root;   /* until bind */
	return 0;
}

/* ---------------------------------------------------------------- bind */

/* Does setting name to v in a running plant act as it does from the start?
 * Two plants of the config, one made with it, one given it before its first
 * step, 200 steps on the inputs that hold them: the same outputs, bit for bit. */
static int param_runtime_ok(const hil_config *c, const char *name, double v)
{
	const hil_plant_ops *ops = c->ops;
	if (!ops->set_param || !ops->create)
		return 0;
	const char *names[HIL_MAX_PARAMS + 1];
	double vals[HIL_MAX_PARAMS + 1];
	size_t n = 0;
	for (size_t i = 0; i < c->n_params && n < HIL_MAX_PARAMS; i++)
		names[n] = c->param_name[i], vals[n++] = c->param_value[i];
	names[n] = name, vals[n] = v;
	void *a = NULL, *b = NULL;
	char err[256];
	int ok = ops->create(&a, c->variant, c->seed, n + 1, names, vals, err, sizeof err) == 0 &&
		 ops->create(&b, c->variant, c->seed, n, names, vals, err, sizeof err) == 0 &&
		 ops->set_param(b, name, v) == 0;
	double u0[HIL_MAX_PORTS], u[HIL_MAX_PORTS], ya[HIL_MAX_PORTS], yb[HIL_MAX_PORTS];
	if (ok && ops->inputs0)
		ops->inputs0(a, u0);
	else
		memset(u0, 0, sizeof u0);
	double dt = 1.0 / c->rate_hz;
	size_t lp = ops->mode_prefix ? strlen(ops->mode_prefix) : 0;
	for (int k = 0; ok && k < 300; k++) {
		/* inputs that move (a delay, a saturation show only then); the
		 * motors' modes stay as they are */
		for (size_t i = 0; i < ops->n_in; i++)
			u[i] = lp && !strncmp(ops->in[i].name, ops->mode_prefix, lp)
				       ? u0[i] : u0[i] + 0.5 * sin(0.05 * k + (double)i);
		int ra = ops->step(a, u, dt), rb = ops->step(b, u, dt);
		ops->outputs(a, ya);
		ops->outputs(b, yb);
		ok = ra == rb && !memcmp(ya, yb, ops->n_out * sizeof ya[0]);
	}
	if (a)
		ops->destroy(a);
	if (b)
		ops->destroy(b);
	return ok;
}

static int bind_param(hf_scenario *s, hf_fault *f, const ynode *m, hf_diag *d, const char *fld)
{
	const hil_plant_ops *ops = s->c->ops;
	char field[96];
	const ynode *n = ymap_get(m, "param");
	const char *v = "buoyancy.excess";
	f->port = f->port2 = -1;
	if (f->kind->target == HF_T_PARAM) {
		snprintf(field, sizeof field, "%s.param", fld);
		if (!n)
			return bad(d, m, field, "missing: the plant parameter TERM.PARAM (hil run --params %s)",
				   ops->name);
		if (scalar(d, n, field, &v))
			return -EINVAL;
	} else if (n) {
		return bad(d, n, fld, "%s names its own parameter", f->kind->name);
	}
	double cur = 0;
	int known = 0;
	void *tmp = NULL;
	char err[200];
	if (ops->get_param && ops->check_param && ops->set_param &&
	    ops->create(&tmp, s->c->variant, s->c->seed, 0, NULL, NULL, err, sizeof err) == 0) {
		known = ops->get_param(tmp, v, &cur) == 0;
		ops->destroy(tmp);
	}
	if (!known)
		return bad(d, n ? n : m, n ? field : fld, "plant %s has no parameter '%s' (hil run --params %s)",
			   ops->name, v, ops->name);
	snprintf(f->param, sizeof f->param, "%s", v);
	/* its range, from the plant's table of terms */
	f->p_lo = f->p_hi = f->p_neutral = NAN;
	size_t ne = 0;
	const plant_ext_desc *ex = ops->extensions ? ops->extensions(&ne) : NULL;
	const char *dot = strchr(v, '.');
	for (size_t i = 0; dot && ex && i < ne; i++) {
		if (strncmp(ex[i].name, v, (size_t)(dot - v)) || ex[i].name[dot - v])
			continue;
		for (size_t j = 0; j < ex[i].n_params; j++)
			if (!strcmp(ex[i].params[j].name, dot + 1))
				f->p_lo = ex[i].params[j].lo, f->p_hi = ex[i].params[j].hi,
				f->p_neutral = ex[i].params[j].neutral;
	}
	double probe = f->p[0];
	if (!strcmp(f->kind->name, "plant.param") &&
	    (ops->check_param(v, probe) ||
	     (!isnan(f->p_lo) && probe != f->p_neutral && (probe < f->p_lo || probe > f->p_hi)))) {
		const ynode *pm = ymap_get(m, "params");
		return bad(d, pm ? pm : m, fld, "%g is outside the range of %s (%g..%g; hil run --params %s)",
			   probe, v, f->p_lo, f->p_hi, ops->name);
	}
	if (strcmp(f->kind->name, "plant.param")) {
		/* a value inside the range for the probe: the plant's own, moved a little */
		probe = cur;
		double step = probe != 0 ? 0.01 * fabs(probe) : 0.001;
		probe = ops->check_param(v, probe - step) == 0 ? probe - step : probe + step;
	}
	if (!param_runtime_ok(s->c, v, probe))
		return bad(d, n ? n : m, n ? field : fld, "%s is fixed when the plant is made (a run's plant "
							  "does not take it from the next step as it would from "
							  "the start): not a parameter a fault can change", v);
	return 0;
}

/* The plant faults that set the plant's own fault parameters (fault.*). */
static int fixed_kind(const hf_kind *k)
{
	return k->seam == HF_SEAM_PARAMS && strcmp(k->name, "plant.param") && strcmp(k->name, "plant.ramp") &&
	       strcmp(k->name, "plant.leak");
}

static int plant_has(const hil_config *c, const char *name, double *cur)
{
	const hil_plant_ops *ops = c->ops;
	void *tmp = NULL;
	char err[200];
	double v = 0;
	int known = 0;
	if (ops->get_param && ops->set_param &&
	    ops->create(&tmp, c->variant, c->seed, 0, NULL, NULL, err, sizeof err) == 0) {
		known = ops->get_param(tmp, name, &v) == 0;
		ops->destroy(tmp);
	}
	if (cur)
		*cur = v;
	return known;
}

static int bind_fixed(hf_scenario *s, hf_fault *f, const ynode *m, hf_diag *d, const char *fld)
{
	const hil_plant_ops *ops = s->c->ops;
	const char *k = f->kind->name, *v = "";
	char field[96];
	const ynode *n = NULL;
	f->port = f->port2 = -1;
	if (ymap_get(m, "param"))
		return bad(d, ymap_get(m, "param"), fld, "%s names its own parameters", k);
	if (f->kind->target != HF_T_NONE) {
		const char *tk = target_key(f->kind->target);
		snprintf(field, sizeof field, "%s.%s", fld, tk);
		if (!(n = ymap_get(m, tk)))
			return bad(d, m, field, "missing: the %s %s acts on", tk, k);
		if (scalar(d, n, field, &v))
			return -EINVAL;
		if (strlen(v) > 20 || strspn(v, "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_") !=
					      strlen(v))
			return bad(d, n, field, "expected a name, got '%s'", v);
	}
	const char *what = f->kind->target == HF_T_MOTOR ? "motor" : f->kind->target == HF_T_SIDE ? "fin side"
			   : f->kind->target == HF_T_HINGE ? "tail hinge" : "";
	f->n_xp = 0;
	if (!strcmp(k, "actuator.locked_rotor")) {
		char pn[96];
		snprintf(pn, sizeof pn, "motor_mode.%s", v);
		if (hil_port_index(ops->in, ops->n_in, pn) < 0)
			return bad(d, n, field, "plant %s has no motor '%s' (no port %s)", ops->name, v, pn);
		snprintf(f->xp[0], sizeof f->xp[0], "fault.locked.%s", v);
		if (!plant_has(s->c, f->xp[0], NULL))
			snprintf(f->xp[0], sizeof f->xp[0], "fault.wheel_locked");
		f->n_xp = 1;
	} else if (!strcmp(k, "plant.fin_damage")) {
		snprintf(f->xp[0], sizeof f->xp[0], "fault.fin_lost.%s", v), f->n_xp = 1;
	} else if (!strcmp(k, "plant.hinge_stuck") || !strcmp(k, "plant.hinge_broken")) {
		snprintf(f->xp[0], sizeof f->xp[0], "fault.%s.%s", k[12] == 's' ? "hinge_stuck" : "hinge_broken", v);
		f->n_xp = 1;
	} else if (!strcmp(k, "plant.bearing_friction")) {
		snprintf(f->xp[0], sizeof f->xp[0], "fault.bearing.viscous_nms");
		snprintf(f->xp[1], sizeof f->xp[1], "fault.bearing.coulomb_nm");
		f->n_xp = 2;
	} else if (!strcmp(k, "plant.current")) {
		snprintf(f->xp[0], sizeof f->xp[0], "fault.current.n_mps");
		snprintf(f->xp[1], sizeof f->xp[1], "fault.current.e_mps");
		snprintf(f->xp[2], sizeof f->xp[2], "fault.current.d_mps");
		f->n_xp = 3;
	}
	for (int j = 0; j < f->n_xp; j++) {
		double cur;
		if (!plant_has(s->c, f->xp[j], &cur)) {
			if (*what)
				return bad(d, n, field, "plant %s has no %s '%s' for %s (no parameter %s)", ops->name,
					   what, v, k, f->xp[j]);
			return bad(d, m, fld, "%s does not act on plant %s (no parameter %s)", k, ops->name,
				   f->xp[j]);
		}
		double probe = f->kind->n_params ? 0.5 * (f->kind->p[j < (int)f->kind->n_params ? j : 0].def) : 1;
		if (probe == 0)
			probe = 0.05;
		if (!param_runtime_ok(s->c, f->xp[j], probe))
			return bad(d, m, fld, "%s: plant %s takes %s only when it is made: not a fault it can "
					      "take while it runs", k, ops->name, f->xp[j]);
	}
	memcpy(f->param, f->xp[0], sizeof f->param < sizeof f->xp[0] ? sizeof f->param : sizeof f->xp[0]);
	f->param[sizeof f->param - 1] = 0;
	f->p_lo = f->p_hi = f->p_neutral = NAN;
	return 0;
}

static int bind_target(hf_scenario *s, hf_fault *f, const ynode *m, hf_diag *d, const char *fld)
{
	const hil_plant_ops *ops = s->c->ops;
	const ynode *n;
	const char *v;
	char field[96];
	f->port = f->port2 = -1;
	f->p_last = NAN;
	if (!strcmp(f->kind->name, "bus.bitrate")) {
		if (ymap_get(m, "message") || ymap_get(m, "id") || ymap_get(m, "direction"))
			return bad(d, m, fld, "bus.bitrate holds every frame both ways: no message, id or "
					      "direction");
		for (size_t i = 0; i < s->n_faults; i++)
			if (&s->f[i] != f && s->f[i].kind == f->kind)
				return bad(d, m, fld, "one bus, one bit rate: faults[%zu] sets it already", i);
		f->match_all = 1, f->dir = 2;
		return 0;
	}
	if (!strcmp(f->kind->name, "bus.link_down")) {
		if (ymap_get(m, "message") || ymap_get(m, "id") || ymap_get(m, "direction"))
			return bad(d, m, fld, "bus.link_down takes the whole bus down: no message, id or direction");
		if (s->mode == HIL_LOCKSTEP)
			return bad(d, m, fld, "bus.link_down stops the lockstep's clock (its PlantSync frames): "
					      "fault it in a realtime scenario (scenario.mode: realtime)");
		f->match_all = 1, f->dir = 3;
		return 0;
	}
	if (f->kind->seam == HF_SEAM_BUS) {
		int fixed_tx = !strcmp(f->kind->name, "sensor.dropout") || !strcmp(f->kind->name, "bus.babble") ||
			       !strcmp(f->kind->name, "bus.inject");
		f->dir = fixed_tx ? 1 : -1;
		if ((n = ymap_get(m, "direction"))) {
			snprintf(field, sizeof field, "%s.direction", fld);
			if (scalar(d, n, field, &v))
				return -EINVAL;
			int dir = !strcmp(v, "tx") ? 1 : !strcmp(v, "rx") ? 0 : -1;
			if (dir < 0)
				return bad(d, n, field, "expected rx (board -> bridge) or tx (bridge -> board), got '%s'", v);
			if (fixed_tx && dir != 1)
				return bad(d, n, field, "%s acts on what the bridge sends: direction tx", f->kind->name);
			f->dir = dir;
		}
		const ynode *mm = ymap_get(m, "message"), *mi = ymap_get(m, "id");
		if (mm && mi)
			return bad(d, mi, fld, "give message or id, not both");
		if (!mm && !mi)
			return bad(d, m, fld, "missing: message: NAME (or all), or id: 0xID");
		if (mm) {
			snprintf(field, sizeof field, "%s.message", fld);
			if (scalar(d, mm, field, &v))
				return -EINVAL;
			if (!strcmp(v, "all")) {
				if (f->kind->target == HF_T_ID)
					return bad(d, mm, field, "%s sends frames of one id: id: 0xID", f->kind->name);
				f->match_all = 1;
			} else {
				const can_msgdef *md = can_dbc_find_name(s->c->dbc, v);
				if (!md)
					return bad(d, mm, field, "no message '%s' in %s", v, s->c->dbc_path);
				if (md == s->c->sync_msg && s->mode == HIL_LOCKSTEP)
					return bad(d, mm, field, "%s is the lockstep's clock (the board answers each "
								 "one before the plant steps on): fault it in a "
								 "realtime scenario", v);
				f->match_id = md->id, f->match_ext = md->ext;
				/* the direction follows from the catalog when not given */
				int is_rx = 0, is_tx = s->c->sync_msg == md;
				for (size_t i = 0; i < s->c->n_rx; i++)
					is_rx |= s->c->rx[i].msg == md;
				for (size_t i = 0; i < s->c->n_tx; i++)
					is_tx |= s->c->tx[i].msg == md;
				if (f->dir < 0)
					f->dir = is_tx ? 1 : is_rx ? 0 : -1;
				if (f->dir == 1 && !is_tx && f->kind->target != HF_T_ID)
					return bad(d, mm, field, "the bridge does not send %s (it is not in the config's "
								 "feedback)", v);
				if (f->dir == 0 && !is_rx)
					return bad(d, mm, field, "the bridge does not take %s (it is not in the config's "
								 "commands)", v);
			}
		} else {
			snprintf(field, sizeof field, "%s.id", fld);
			if (scalar(d, mi, field, &v))
				return -EINVAL;
			char *end;
			errno = 0;
			unsigned long long id = strtoull(v, &end, 0);
			if (end == v || *end || errno || id > 0x1FFFFFFFull)
				return bad(d, mi, field, "expected a CAN id (0x123, 0x1ABCDE00), got '%s'", v);
			f->match_id = (uint32_t)id, f->match_ext = id > 0x7FF;
		}
		if (f->dir < 0)
			return bad(d, m, fld, "missing: direction: rx (board -> bridge) or tx (bridge -> board)");
		if (f->kind->target == HF_T_ID && f->match_all)
			return bad(d, m, fld, "%s needs one id", f->kind->name);
		if (f->match_all && !strcmp(f->kind->name, "bus.freeze"))
			return bad(d, mm, fld, "bus.freeze repeats one message's last frame: name the message");
		return 0;
	}
	if (fixed_kind(f->kind))
		return bind_fixed(s, f, m, d, fld);
	if (f->kind->seam == HF_SEAM_PARAMS)
		return bind_param(s, f, m, d, fld);
	const char *tk = target_key(f->kind->target);
	if (!(n = ymap_get(m, tk))) {
		snprintf(field, sizeof field, "%s.%s", fld, tk);
		return bad(d, m, field, "missing: the %s %s acts on", tk, f->kind->name);
	}
	snprintf(field, sizeof field, "%s.%s", fld, tk);
	if (scalar(d, n, field, &v))
		return -EINVAL;
	char pn[160];
	if (f->kind->target == HF_T_PORT) {
		f->port = hil_port_index(ops->out, ops->n_out, v);
		if (f->port < 0)
			return bad(d, n, field, "plant %s has no output port '%s'", ops->name, v);
		return 0;
	}
	if (f->kind->target == HF_T_MOTOR) {
		const char *in_pre = !strcmp(f->kind->name, "actuator.voltage_limit") ? "motor_v." : "motor_mode.";
		if (f->kind->seam == HF_SEAM_INPUTS) {
			snprintf(pn, sizeof pn, "%s%s", in_pre, v);
			f->port = hil_port_index(ops->in, ops->n_in, pn);
		} else {
			snprintf(pn, sizeof pn, "enc_counts.%s", v);
			f->port = hil_port_index(ops->out, ops->n_out, pn);
			snprintf(pn, sizeof pn, "enc_vel.%s", v);
			f->port2 = hil_port_index(ops->out, ops->n_out, pn);
		}
		if (f->port < 0)
			return bad(d, n, field, "plant %s has no motor '%s' (no port %s)", ops->name, v, pn);
		return 0;
	}
	snprintf(pn, sizeof pn, "servo.%s", v);
	f->port = hil_port_index(ops->in, ops->n_in, pn);
	snprintf(pn, sizeof pn, "servo_pos.%s", v);
	f->port2 = hil_port_index(ops->out, ops->n_out, pn);
	if (f->port < 0)
		return bad(d, n, field, "plant %s has no servo '%s'", ops->name, v);
	return 0;
}

static int bind_fault(hf_scenario *s, size_t i, const ynode *m, hf_diag *d)
{
	static const char *const keys[] = {"name", "kind", "message", "id", "port", "motor", "servo",
					   "param", "side", "hinge", "direction", "at_s", "at_tick", "when", "after_frames",
					   "random_at_s", "on_event", "duration_s", "repeat", "every_s", "params",
					   NULL};
	hf_fault *f = &s->f[i];
	char fld[48], field[96];
	snprintf(fld, sizeof fld, "faults[%zu]", i);
	if (m->kind != Y_MAP)
		return bad(d, m, fld, "expected a map (name, kind, its target, a trigger, params)");
	if (check_keys(d, m, fld, keys))
		return -EINVAL;
	f->line = m->line, f->col = m->col;
	const ynode *n;
	const char *v;
	if (!(n = ymap_get(m, "kind")))
		return bad(d, m, fld, "missing: kind (hil faults --list)");
	snprintf(field, sizeof field, "%s.kind", fld);
	if (scalar(d, n, field, &v))
		return -EINVAL;
	if (!(f->kind = hf_kind_find(v)))
		return bad(d, n, field, "no fault kind '%s' (hil faults --list)", v);
	snprintf(f->name, sizeof f->name, "%s%zu", f->kind->name, i);
	if ((n = ymap_get(m, "name"))) {
		snprintf(field, sizeof field, "%s.name", fld);
		if (scalar(d, n, field, &v))
			return -EINVAL;
		size_t l = strlen(v);
		if (!l || l >= sizeof f->name || strspn(v, "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
							 "0123456789_-") != l)
			return bad(d, n, field, "a name of letters, digits, _ and - (at most %zu), got '%s'",
				   sizeof f->name - 1, v);
		for (size_t j = 0; j < i; j++)
			if (!strcmp(s->f[j].name, v))
				return bad(d, n, field, "'%s' names faults[%zu] already", v, j);
		snprintf(f->name, sizeof f->name, "%s", v);
	}
	for (size_t j = 0; j < f->kind->n_params; j++)
		f->p[j] = f->kind->p[j].def;
	if ((n = ymap_get(m, "params"))) {
		snprintf(field, sizeof field, "%s.params", fld);
		if (n->kind != Y_MAP)
			return bad(d, n, field, "expected a map {NAME: VALUE}");
		for (size_t k = 0; k < n->n; k++) {
			const char *pn = n->keys[k]->value ? n->keys[k]->value : "";
			size_t j = 0;
			while (j < f->kind->n_params && strcmp(f->kind->p[j].name, pn))
				j++;
			if (j == f->kind->n_params) {
				char list[200] = "";
				for (size_t q = 0; q < f->kind->n_params; q++)
					snprintf(list + strlen(list), sizeof list - strlen(list), "%s%s", q ? ", " : "",
						 f->kind->p[q].name);
				return bad(d, n->keys[k], field, "%s has no parameter '%s' (%s)", f->kind->name, pn,
					   f->kind->n_params ? list : "it takes none");
			}
			snprintf(field, sizeof field, "%s.params.%s", fld, pn);
			if (number(d, n->vals[k], field, f->kind->p[j].lo, f->kind->p[j].hi, &f->p[j]))
				return -EINVAL;
		}
	}
	if (bind_target(s, f, m, d, fld))
		return -EINVAL;
	/* the trigger: one of them */
	static const char *const trig[] = {"at_s", "at_tick", "when", "after_frames", "random_at_s",
					   "on_event"};
	const ynode *tn = NULL;
	int which = -1;
	for (int k = 0; k < 6; k++)
		if ((n = ymap_get(m, trig[k]))) {
			if (tn)
				return bad(d, n, fld, "one trigger a fault: %s and %s", trig[which], trig[k]);
			tn = n, which = k;
		}
	double rate = s->c->rate_hz;
	int64_t n_ticks = (int64_t)llround(s->duration_s * rate);
	double x;
	snprintf(field, sizeof field, "%s.%s", fld, which >= 0 ? trig[which] : "at_s");
	switch (which) {
	case -1:
		return bad(d, m, fld, "missing: a trigger (at_s, at_tick, when, after_frames, random_at_s, "
				      "on_event)");
	case 0:
		if (number(d, tn, field, 0, s->duration_s, &x))
			return -EINVAL;
		f->trig = HF_TRIG_AT, f->start_tick = llround(x * rate);
		break;
	case 1:
		if (number(d, tn, field, 0, (double)n_ticks, &x))
			return -EINVAL;
		if (x != floor(x))
			return bad(d, tn, field, "expected a whole tick");
		f->trig = HF_TRIG_AT, f->start_tick = (int64_t)x;
		break;
	case 2:
		f->trig = HF_TRIG_WHEN;
		if (compile(s, &f->when, tn, field, d))
			return -EINVAL;
		break;
	case 3: {
		static const char *const ak[] = {"message", "id", "count", NULL};
		if (tn->kind != Y_MAP)
			return bad(d, tn, field, "expected {message: NAME, count: N}");
		if (check_keys(d, tn, field, ak))
			return -EINVAL;
		const ynode *am = ymap_get(tn, "message"), *ai = ymap_get(tn, "id"), *ac = ymap_get(tn, "count");
		if (!ac || (!am && !ai))
			return bad(d, tn, field, "expected {message: NAME, count: N}");
		if (am) {
			if (scalar(d, am, field, &v))
				return -EINVAL;
			const can_msgdef *md = can_dbc_find_name(s->c->dbc, v);
			if (!md)
				return bad(d, am, field, "no message '%s' in %s", v, s->c->dbc_path);
			f->count_id = md->id, f->count_ext = md->ext;
		} else {
			if (scalar(d, ai, field, &v))
				return -EINVAL;
			char *end;
			unsigned long long id = strtoull(v, &end, 0);
			if (end == v || *end || id > 0x1FFFFFFFull)
				return bad(d, ai, field, "expected a CAN id, got '%s'", v);
			f->count_id = (uint32_t)id, f->count_ext = id > 0x7FF;
		}
		if (number(d, ac, field, 1, 1e12, &x))
			return -EINVAL;
		f->trig = HF_TRIG_AFTER_FRAMES, f->count_n = (uint64_t)x;
		break;
	}
	case 4: {
		if (tn->kind != Y_SEQ || tn->n != 2)
			return bad(d, tn, field, "expected [FROM, TO] in seconds");
		double a, b;
		if (number(d, tn->vals[0], field, 0, s->duration_s, &a) ||
		    number(d, tn->vals[1], field, a, s->duration_s, &b))
			return -EINVAL;
		/* drawn now, from the fault's own generator: the same every run */
		f->trig = HF_TRIG_AT, f->start_tick = llround((a + (b - a) * rng_u(&f->rng)) * rate);
		break;
	}
	case 5: {
		static const char *const ek[] = {"kind", "what", "count", NULL};
		static const struct { const char *name; int kind; } evk[] = {
			{"stale", HIL_EVK_STALE}, {"fresh", HIL_EVK_FRESH},
			{"lockstep_timeout", HIL_EVK_LOCKSTEP_TIMEOUT}, {"reject", HIL_EVK_REJECT},
			{"overrun", HIL_EVK_OVERRUN}, {"plant_error", HIL_EVK_PLANT_ERROR},
			{"clamped", HIL_EVK_TX_CLAMP}};
		if (tn->kind != Y_MAP)
			return bad(d, tn, field, "expected {kind: stale|fresh|reject|overrun|lockstep_timeout|"
						 "plant_error|clamped, what: NAME, count: N}");
		if (check_keys(d, tn, field, ek))
			return -EINVAL;
		const ynode *kn = ymap_get(tn, "kind"), *wn = ymap_get(tn, "what"), *cn = ymap_get(tn, "count");
		if (!kn)
			return bad(d, tn, field, "missing: kind (stale, fresh, reject, overrun, lockstep_timeout, "
						 "plant_error, clamped)");
		if (scalar(d, kn, field, &v))
			return -EINVAL;
		f->ev_kind = -1;
		for (size_t k = 0; k < sizeof evk / sizeof evk[0]; k++)
			if (!strcmp(evk[k].name, v))
				f->ev_kind = evk[k].kind;
		if (f->ev_kind < 0)
			return bad(d, kn, field, "no bridge event '%s' (stale, fresh, reject, overrun, "
						 "lockstep_timeout, plant_error, clamped)", v);
		if (wn) {
			if (scalar(d, wn, field, &v))
				return -EINVAL;
			if (strlen(v) >= sizeof f->ev_what)
				return bad(d, wn, field, "too long");
			snprintf(f->ev_what, sizeof f->ev_what, "%s", v);
		}
		x = 1;
		if (cn && number(d, cn, field, 1, 1e12, &x))
			return -EINVAL;
		f->trig = HF_TRIG_EVENT, f->count_n = (uint64_t)x;
		break;
	}
	}
	f->repeat = 1;
	if ((n = ymap_get(m, "duration_s"))) {
		snprintf(field, sizeof field, "%s.duration_s", fld);
		if (number(d, n, field, 0, 86400, &x))
			return -EINVAL;
		f->dur_ticks = llround(x * rate);
		if (x > 0 && f->dur_ticks < 1)
			f->dur_ticks = 1;
	}
	if ((n = ymap_get(m, "repeat"))) {
		snprintf(field, sizeof field, "%s.repeat", fld);
		if (number(d, n, field, 1, 1e6, &x))
			return -EINVAL;
		if (x != floor(x))
			return bad(d, n, field, "expected a whole number of activations");
		f->repeat = (int)x;
	}
	if ((n = ymap_get(m, "every_s"))) {
		snprintf(field, sizeof field, "%s.every_s", fld);
		if (f->trig != HF_TRIG_AT)
			return bad(d, n, field, "every_s spaces the repeats of a timed trigger (at_s, at_tick)");
		if (number(d, n, field, 1.0 / rate, 86400, &x))
			return -EINVAL;
		f->every_ticks = llround(x * rate);
		if (f->dur_ticks == 0 || f->dur_ticks > f->every_ticks)
			return bad(d, n, field, "each activation (duration_s) must end before the next starts");
	}
	if (f->repeat > 1 && f->trig == HF_TRIG_AT && !f->every_ticks)
		return bad(d, ymap_get(m, "repeat"), fld, "repeat of a timed trigger needs every_s");
	if (f->repeat > 1 && f->trig != HF_TRIG_AT && !f->dur_ticks)
		return bad(d, ymap_get(m, "repeat"), fld, "repeat needs a duration_s: a fault to the end "
							  "cannot start again");
	if (f->port2 < 0 && (!strcmp(f->kind->name, "actuator.servo_jam")))
		return bad(d, m, fld, "the servo has no position port to jam it at");
	return 0;
}

static int bind_expect(hf_scenario *s, size_t i, const ynode *m, hf_diag *d)
{
	static const char *const keys[] = {"name", "within_s", "after", "that", "always", "never",
					   "eventually", "during", NULL};
	hf_expect *e = &s->e[i];
	char fld[48], field[96];
	snprintf(fld, sizeof fld, "expect[%zu]", i);
	if (m->kind != Y_MAP)
		return bad(d, m, fld, "expected a map: always:, never:, eventually: or within_s + after + that");
	if (check_keys(d, m, fld, keys))
		return -EINVAL;
	e->line = m->line, e->col = m->col;
	const ynode *al = ymap_get(m, "always"), *nv = ymap_get(m, "never"), *ev = ymap_get(m, "eventually"),
		    *wi = ymap_get(m, "within_s"), *th = ymap_get(m, "that"), *af = ymap_get(m, "after");
	int forms = !!al + !!nv + !!ev + !!wi;
	if (forms != 1)
		return bad(d, m, fld, forms ? "one of always, never, eventually, within_s an expectation"
					    : "missing: always:, never:, eventually: or within_s + after + that");
	const ynode *pn;
	if (wi) {
		if (!th || !af)
			return bad(d, m, fld, "within_s needs after: FAULT and that: PREDICATE");
		snprintf(field, sizeof field, "%s.within_s", fld);
		if (number(d, wi, field, 0, 86400, &e->within_s))
			return -EINVAL;
		const char *v;
		snprintf(field, sizeof field, "%s.after", fld);
		if (scalar(d, af, field, &v))
			return -EINVAL;
		e->after = -1;
		for (size_t j = 0; j < s->n_faults; j++)
			if (!strcmp(s->f[j].name, v))
				e->after = (int)j;
		if (e->after < 0)
			return bad(d, af, field, "no fault named '%s' in this scenario", v);
		e->kind = HF_EXP_WITHIN, pn = th;
		snprintf(field, sizeof field, "%s.that", fld);
	} else {
		if (th || af)
			return bad(d, th ? th : af, fld, "that and after go with within_s");
		e->kind = al ? HF_EXP_ALWAYS : nv ? HF_EXP_NEVER : HF_EXP_EVENTUALLY;
		pn = al ? al : nv ? nv : ev;
		snprintf(field, sizeof field, "%s.%s", fld, al ? "always" : nv ? "never" : "eventually");
	}
	if (compile(s, &e->pred, pn, field, d))
		return -EINVAL;
	e->during = -1;
	const ynode *du = ymap_get(m, "during");
	const char *v;
	if (du) {
		snprintf(field, sizeof field, "%s.during", fld);
		if (e->kind != HF_EXP_ALWAYS && e->kind != HF_EXP_NEVER)
			return bad(d, du, field, "during goes with always or never");
		if (scalar(d, du, field, &v))
			return -EINVAL;
		for (size_t j = 0; j < s->n_faults; j++)
			if (!strcmp(s->f[j].name, v))
				e->during = (int)j;
		if (e->during < 0)
			return bad(d, du, field, "no fault named '%s' in this scenario", v);
	}
	const ynode *nm = ymap_get(m, "name");
	if (nm) {
		if (scalar(d, nm, fld, &v))
			return -EINVAL;
		snprintf(e->name, sizeof e->name, "%s", v);
	} else if (wi) {
		snprintf(e->name, sizeof e->name, "within %g s after %s: %s", e->within_s,
			 s->f[e->after].name, e->pred.text);
	} else {
		snprintf(e->name, sizeof e->name, "%s%s%s: %s", al ? "always" : nv ? "never" : "eventually",
			 e->during >= 0 ? " during " : "", e->during >= 0 ? s->f[e->during].name : "",
			 e->pred.text);
	}
	return 0;
}

int hf_scenario_bind(hf_scenario *s, const hil_config *c, hf_diag *d)
{
	ynode *root = s->tree;
	s->tree = NULL;
	memset(d, 0, sizeof *d);
	snprintf(d->file, sizeof d->file, "%s", s->path);
	s->c = c;
	s->dt_s = 1.0 / c->rate_hz;
	s->n_out = c->ops->n_out, s->n_in = c->ops->n_in;
	if (s->duration_s <= 0)
		s->duration_s = c->duration_s;
	if (!s->seed_set)
		s->seed = c->seed;
	s->n_slot = 2 * s->n_out + s->n_in + 1 + HF_MAX_SIGS;
	s->slot = malloc(s->n_slot * sizeof *s->slot);
	int rc = s->slot ? 0 : -ENOMEM;
	for (size_t i = 0; !rc && i < s->n_slot; i++)
		s->slot[i] = NAN;
	const ynode *fs = root ? ymap_get(root, "faults") : NULL, *es = root ? ymap_get(root, "expect") : NULL;
	if (!rc && fs && fs->kind != Y_SEQ)
		rc = bad(d, fs, "faults", "expected a list of faults (- kind: ...)");
	if (!rc && es && es->kind != Y_SEQ)
		rc = bad(d, es, "expect", "expected a list of expectations (- always: ...)");
	if (!rc && fs && fs->n > HF_MAX_FAULTS)
		rc = bad(d, fs->vals[HF_MAX_FAULTS], "faults", "at most %d faults a scenario", HF_MAX_FAULTS);
	if (!rc && es && es->n > HF_MAX_EXPECT)
		rc = bad(d, es->vals[HF_MAX_EXPECT], "expect", "at most %d expectations", HF_MAX_EXPECT);
	for (size_t i = 0; !rc && fs && i < fs->n; i++) {
		s->f[i].rng = s->seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull * (i + 1);
		rc = bind_fault(s, i, fs->vals[i], d);
		s->n_faults = i + 1;
	}
	for (size_t i = 0; !rc && es && i < es->n; i++) {
		rc = bind_expect(s, i, es->vals[i], d);
		s->n_expect = i + 1;
	}
	for (size_t i = 0; !rc && i < s->n_faults; i++) {
		snprintf(s->name_buf[2 * i], sizeof s->name_buf[0], "%s on", s->f[i].name);
		snprintf(s->name_buf[2 * i + 1], sizeof s->name_buf[0], "%s off", s->f[i].name);
		s->names[2 * i] = s->name_buf[2 * i], s->names[2 * i + 1] = s->name_buf[2 * i + 1];
	}
	ytree_free(root);
	return rc;
}

void hf_scenario_free(hf_scenario *s)
{
	ytree_free(s->tree);
	s->tree = NULL;
	free(s->slot);
	s->slot = NULL;
}

/* ---------------------------------------------------------------- hooks */

static void note(hf_scenario *s, int64_t tick, int arg)
{
	if (s->n_act < sizeof s->act_arg / sizeof s->act_arg[0])
		s->act_tick[s->n_act] = tick, s->act_arg[s->n_act++] = arg;
	else
		s->act_unlisted++;
	if (s->ev_n == sizeof s->ev_arg / sizeof s->ev_arg[0]) {
		s->ev_lost++;
		return;
	}
	s->ev_tick[s->ev_n] = tick, s->ev_arg[s->ev_n++] = arg;
}

static void switch_on(hf_scenario *s, hf_fault *f, int64_t tick)
{
	f->active = 1, f->n_on++, f->on_tick = tick;
	f->off_tick = f->dur_ticks ? tick + f->dur_ticks : INT64_MAX;
	f->have_last = 0, f->injected = 0, f->burst_left = 0, f->babble_acc = 0;
	if (f->port >= 0 && f->kind->seam == HF_SEAM_OUTPUTS) {
		f->held = s->slot[s->n_out + (size_t)f->port];   /* the true reading now */
		f->base = f->held;
	}
	if (!strcmp(f->kind->name, "actuator.servo_jam") && f->port2 >= 0)
		f->held = s->slot[s->n_out + (size_t)f->port2];
	if (!strcmp(f->kind->name, "bus.freeze")) {
		f->frozen = f->last;
		f->have_frozen = f->have_last_frame;   /* none yet: the frames pass as they are */
	}
	note(s, tick, (int)(2 * (size_t)(f - s->f)));
	/* expectations waiting on it open a window */
	for (size_t i = 0; i < s->n_expect; i++) {
		hf_expect *e = &s->e[i];
		if (e->kind == HF_EXP_WITHIN && e->after == (int)(f - s->f) && e->window_end < 0 &&
		    !(e->decided && !e->ok)) {
			e->window_start = tick;
			e->window_end = tick + llround(e->within_s / s->dt_s);
			e->n_windows++;
		}
	}
}

static void switch_off(hf_scenario *s, hf_fault *f, int64_t tick)
{
	f->active = 0;
	note(s, tick, (int)(2 * (size_t)(f - s->f) + 1));
	if (f->trig == HF_TRIG_WHEN)
		f->armed = 1;   /* again once the predicate is false */
}

static void triggers(hf_scenario *s, int64_t tick)
{
	for (size_t i = 0; i < s->n_faults; i++) {
		hf_fault *f = &s->f[i];
		if (f->active && tick >= f->off_tick)
			switch_off(s, f, tick);
		if (f->active || f->n_on >= f->repeat)
			continue;
		int go = 0;
		double m;
		switch (f->trig) {
		case HF_TRIG_AT:
			go = tick == f->start_tick + (int64_t)f->n_on * f->every_ticks;
			break;
		case HF_TRIG_WHEN: {
			int t = eval(s, &f->when, &m);
			if (f->armed && t == 0)
				f->armed = 0;
			go = t == 1 && !f->armed;
			break;
		}
		case HF_TRIG_AFTER_FRAMES:
			go = f->seen >= f->count_n * (uint64_t)(f->n_on + 1);
			break;
		case HF_TRIG_EVENT:
			go = f->ev_seen >= f->count_n * (uint64_t)(f->n_on + 1);
			break;
		}
		if (go)
			switch_on(s, f, tick);
	}
}

static void judge(hf_scenario *s, int64_t tick)
{
	double t_s = (double)tick * s->dt_s;
	for (size_t i = 0; i < s->n_expect; i++) {
		hf_expect *e = &s->e[i];
		if (e->decided && (e->kind != HF_EXP_WITHIN || !e->ok))
			continue;
		double m;
		int t;
		switch (e->kind) {
		case HF_EXP_ALWAYS:
		case HF_EXP_NEVER:
			if (e->during >= 0 && !s->f[e->during].acted)
				break;
			t = eval(s, &e->pred, &m);
			if (t < 0)
				break;
			e->ticks_judged++;
			if (e->kind == HF_EXP_NEVER)
				t = !t, m = -m;
			if (isnan(e->margin) || m < e->margin)
				e->margin = m, e->margin_t_s = t_s;
			if (!t) {
				e->decided = 1, e->ok = 0, e->t_s = t_s;
				snprintf(e->why, sizeof e->why, "%s at t = %.3f s", e->kind == HF_EXP_NEVER
					 ? "became true" : "became false", t_s);
			}
			break;
		case HF_EXP_EVENTUALLY:
			t = eval(s, &e->pred, &m);
			if (t >= 0)
				e->ticks_judged++;
			if (t >= 0 && (isnan(e->margin) || m > e->margin))
				e->margin = m, e->margin_t_s = t_s;
			if (t == 1) {
				e->decided = 1, e->ok = 1, e->t_s = t_s;
				snprintf(e->why, sizeof e->why, "held from t = %.3f s", t_s);
			}
			break;
		case HF_EXP_WITHIN:
			if (e->window_end < 0)
				break;
			t = eval(s, &e->pred, &m);
			e->ticks_judged++;
			if (t == 1) {
				double lat = (double)(tick - e->window_start) * s->dt_s;
				if (lat > e->worst_latency_s || !e->n_met)
					e->worst_latency_s = lat;
				e->n_met++;
				e->window_end = -1;
				e->ok = 1, e->decided = 1, e->t_s = t_s;
				e->margin = e->within_s - e->worst_latency_s, e->margin_t_s = t_s;
			} else if (tick >= e->window_end) {
				e->decided = 1, e->ok = 0, e->window_end = -1;
				e->t_s = t_s;
				snprintf(e->why, sizeof e->why, "not by t = %.3f s (%g s after %s came on at %.3f s)",
					 t_s, e->within_s, s->f[e->after].name, (double)e->window_start * s->dt_s);
			}
			break;
		}
	}
}

static int match(const hf_scenario *s, const hf_fault *f, const can_msg *m)
{
	if (m->flags & CAN_MSG_ERR)
		return 0;
	/* message: all leaves the lockstep's clock alone */
	if (f->match_all && s->mode == HIL_LOCKSTEP && s->c->sync_msg && m->id == s->c->sync_msg->id &&
	    ((m->flags & CAN_MSG_EFF) != 0) == (s->c->sync_msg->ext != 0))
		return 0;
	return f->match_all ||
	       (m->id == f->match_id && ((m->flags & CAN_MSG_EFF) != 0) == (f->match_ext != 0));
}

static void see_signals(hf_scenario *s, const can_msg *m)
{
	if (!s->n_sigs || (m->flags & CAN_MSG_ERR))
		return;
	const can_msgdef *md = can_dbc_find_id(s->c->dbc, m->id, (m->flags & CAN_MSG_EFF) != 0);
	if (!md)
		return;
	double phys[CAN_MAX_SIGS];
	uint8_t act[CAN_MAX_SIGS];
	int decoded = 0;
	for (size_t j = 0; j < s->n_sigs; j++) {
		if (s->sig[j].msg != md)
			continue;
		if (!decoded) {
			if (can_msg_decode(md, m, phys, act) < 0)
				return;
			decoded = 1;
		}
		if (act[s->sig[j].sig])
			s->slot[2 * s->n_out + s->n_in + 1 + j] = phys[s->sig[j].sig];
	}
}

static void count_frame(hf_scenario *s, const can_msg *m)
{
	for (size_t i = 0; i < s->n_faults; i++) {
		hf_fault *f = &s->f[i];
		if (f->trig == HF_TRIG_AFTER_FRAMES && !(m->flags & CAN_MSG_ERR) && m->id == f->count_id &&
		    ((m->flags & CAN_MSG_EFF) != 0) == (f->count_ext != 0))
			f->seen++;
	}
}

static void q_push(hf_fault *f, const can_msg *m, int64_t due)
{
	if (f->q_len == HF_QUEUE) {
		f->queue_full++;
		f->dropped++;
		return;
	}
	if (!strcmp(f->kind->name, "bus.delay") && f->p[2] > 0.5 && due < f->q_last)   /* keep the order */
		due = f->q_last;
	f->q_last = due;
	size_t at = (f->q_head + f->q_len++) % HF_QUEUE;
	f->q[at] = *m, f->q_tick[at] = due;
}

/* A frame through the bus faults of one direction: 0 gone (or held), 1 on. */
static int bus_faults(hf_scenario *s, int dir, int64_t tick, can_msg *m)
{
	for (size_t i = 0; i < s->n_faults && !s->replay; i++) {
		hf_fault *f = &s->f[i];
		if (f->dir == 3) {   /* bus.link_down */
			if (!f->active || (m->flags & CAN_MSG_ERR))
				continue;
			f->hit++;
			if (s->link_real)
				continue;   /* the interface is down: the socket refuses it */
			f->dropped++;
			return 0;
		}
		if (f->kind->seam != HF_SEAM_BUS || (f->dir != dir && f->dir != 2) || !match(s, f, m))
			continue;
		const char *k = f->kind->name + 4;
		if (f->dir == 2) {   /* bus.bitrate: on the bus, in arbitration */
			if (!f->active)
				continue;
			f->hit++;
			if (f->q_len == HF_QUEUE) {
				f->queue_full++, f->dropped++;
				return 0;
			}
			size_t at = (f->q_head + f->q_len++) % HF_QUEUE;
			f->q[at] = *m, f->q_tick[at] = tick, f->q_dir[at] = (unsigned char)dir;
			f->delayed++;
			return 0;
		}
		if (!f->active) {
			if (!strcmp(k, "freeze"))
				f->last = *m, f->have_last_frame = 1;
			continue;
		}
		f->hit++;
		if (!strcmp(k, "drop") || !strcmp(f->kind->name, "sensor.dropout")) {
			int lose = f->kind->name[0] == 's';
			if (!lose && f->burst_left > 0)
				f->burst_left--, lose = 1;
			else if (!lose && rng_u(&f->rng) < f->p[0])
				f->burst_left = (int)f->p[1] - 1, lose = 1;
			if (lose) {
				f->dropped++;
				return 0;
			}
		} else if (!strcmp(k, "corrupt")) {
			if (rng_u(&f->rng) < f->p[0]) {
				f->corrupted++;
				for (int b = 0; b < (int)f->p[1] && m->len; b++) {
					unsigned bit = (unsigned)(rng_next(&f->rng) % (8u * m->len));
					m->data[bit / 8] ^= (uint8_t)(1u << (bit % 8));
				}
				if (f->p[2] >= 0) {
					unsigned len = (unsigned)f->p[2];
					if (len > m->len)
						memset(m->data + m->len, 0, len - m->len);
					m->len = (uint8_t)len;
				}
			}
		} else if (!strcmp(k, "freeze")) {
			if (f->have_frozen) {
				memcpy(m->data, f->frozen.data, sizeof m->data);
				m->len = f->frozen.len;
				f->corrupted++;
			}
		} else if (!strcmp(k, "delay")) {
			double d = f->p[0] + f->p[1] * rng_u(&f->rng);
			int64_t due = tick + llround(d / s->dt_s);
			if (due > tick) {
				f->delayed++;
				q_push(f, m, due);
				return 0;
			}
		} else if (!strcmp(k, "reorder")) {
			if (f->q_len) {   /* one is held: this one overtakes it, and it follows */
				f->q_tick[f->q_head] = dir ? tick : tick + 1;
				f->reordered++;
			} else if (rng_u(&f->rng) < f->p[0]) {
				f->delayed++;
				q_push(f, m, tick + (int64_t)fmax(1, llround(f->p[1] / s->dt_s)));
				return 0;
			}
		} else if (!strcmp(k, "duplicate")) {
			if (rng_u(&f->rng) < f->p[0]) {
				f->duplicated++;
				q_push(f, m, dir ? tick : tick + 1);
			}
		}
	}
	return 1;
}

static int h_rx_frame(void *ctx, int64_t tick, can_msg *f)
{
	hf_scenario *s = ctx;
	count_frame(s, f);
	int pass = bus_faults(s, 0, tick, f);
	if (pass)
		see_signals(s, f);
	return pass;
}

static int h_tx_frame(void *ctx, int64_t tick, can_msg *f)
{
	hf_scenario *s = ctx;
	count_frame(s, f);
	int pass = bus_faults(s, 1, tick, f);
	if (pass)
		see_signals(s, f);
	return pass;
}

/* The bits a classic CAN frame takes on the wire: SOF to the CRC stuffed
 * (a bit of the other level after five equal ones, counted on the real
 * stream, CRC-15 included), then the CRC delimiter, ACK, EOF and the
 * inter-frame space.  An FD frame is counted as a classic one of its length. */
unsigned hf_frame_bits(const can_msg *m, int stuffing)
{
	unsigned char b[200];
	unsigned n = 0, len = m->len > 64 ? 64 : m->len;
	int ext = (m->flags & CAN_MSG_EFF) != 0, rtr = (m->flags & CAN_MSG_RTR) != 0;
	unsigned dlc = len <= 8 ? len : 15;
	b[n++] = 0;   /* SOF */
	if (ext) {
		for (int i = 28; i >= 18; i--)
			b[n++] = (m->id >> i) & 1;
		b[n++] = 1, b[n++] = 1;   /* SRR, IDE */
		for (int i = 17; i >= 0; i--)
			b[n++] = (m->id >> i) & 1;
		b[n++] = (unsigned char)rtr, b[n++] = 0, b[n++] = 0;   /* RTR, r1, r0 */
	} else {
		for (int i = 10; i >= 0; i--)
			b[n++] = (m->id >> i) & 1;
		b[n++] = (unsigned char)rtr, b[n++] = 0, b[n++] = 0;   /* RTR, IDE, r0 */
	}
	for (int i = 3; i >= 0; i--)
		b[n++] = (dlc >> i) & 1;
	unsigned bytes = rtr ? 0 : len > 8 ? 8 : len;   /* the stream holds 8; the rest counted below */
	for (unsigned j = 0; j < bytes; j++)
		for (int i = 7; i >= 0; i--)
			b[n++] = (m->data[j] >> i) & 1;
	unsigned crc = 0;
	for (unsigned i = 0; i < n; i++) {
		unsigned nxt = b[i] ^ ((crc >> 14) & 1);
		crc = (crc << 1) & 0x7FFF;
		if (nxt)
			crc ^= 0x4599;
	}
	for (int i = 14; i >= 0; i--)
		b[n++] = (crc >> i) & 1;
	/* the stream as sent: after five equal bits, one of the other level,
	 * which itself counts towards the next run */
	unsigned stuff = 0, run = 0, last = 2;
	for (unsigned i = 0; stuffing && i < n; i++) {
		run = b[i] == last ? run + 1 : 1;
		last = b[i];
		if (run == 5) {
			stuff++;
			last = !last, run = 1;
		}
	}
	unsigned extra = len > 8 && !rtr ? 8 * (len - 8) : 0;
	return n + stuff + extra + 1 + 2 + 7 + 3;
}

/* bus.bitrate, once a tick: the frames that finish crossing the bus during
 * it, in arbitration order (the lowest id of those waiting first), within
 * its bit time; they come out of the queue marked for release. */
static void bus_pass(hf_scenario *s, hf_fault *f, int64_t tick)
{
	if (f->bus_tick == tick + 1)
		return;
	f->bus_tick = tick + 1;
	if (!f->active) {   /* the fault is over: what waited crosses now */
		for (size_t k = 0; k < f->q_len; k++) {
			size_t at = (f->q_head + k) % HF_QUEUE;
			if (f->q_dir[at] < 2)
				f->q_dir[at] += 2;
		}
		f->bus_bits = 0;
		return;
	}
	if (!f->q_len) {
		f->bus_bits = 0;   /* an idle bus keeps nothing for later */
		return;
	}
	f->bus_bits += f->p[0] * s->dt_s;
	f->busy_ticks++;
	/* the queue is in arrival order; pick the lowest id of those waiting,
	 * send it if its bits fit, repeat */
	for (;;) {
		size_t best = SIZE_MAX;
		uint64_t bid = UINT64_MAX;
		for (size_t k = 0; k < f->q_len; k++) {
			size_t at = (f->q_head + k) % HF_QUEUE;
			if (f->q_dir[at] >= 2)   /* done, waiting for its seam */
				continue;
			/* arbitration: the first 11 id bits, then (SRR/IDE recessive) an
			 * 11-bit id before a 29-bit one, then the 18 low bits */
			uint64_t id = f->q[at].id;
			uint64_t key = (f->q[at].flags & CAN_MSG_EFF)
					       ? ((id >> 18) << 19) | (1u << 18) | (id & 0x3FFFF)
					       : (id & 0x7FF) << 19;
			if (key < bid)
				bid = key, best = at;
		}
		if (best == SIZE_MAX)
			break;
		unsigned bits = hf_frame_bits(&f->q[best], f->p[1] > 0.5);
		if (bits > f->bus_bits)
			break;
		f->bus_bits -= bits;
		f->bits_sent += bits;
		if (tick - f->q_tick[best] > f->max_wait_ticks)
			f->max_wait_ticks = tick - f->q_tick[best];
		f->q_dir[best] += 2;   /* 2: to be received, 3: to be sent */
	}
}

static size_t release(hf_scenario *s, int dir, int64_t tick, can_msg *out, size_t max)
{
	size_t n = 0;
	if (s->replay)
		return 0;
	for (size_t i = 0; i < s->n_faults; i++) {
		hf_fault *f = &s->f[i];
		if (f->dir != 2 || !f->q_len)
			continue;
		bus_pass(s, f, tick);
		/* take out the done frames of this direction, keep the order of the rest */
		size_t w = 0, len = f->q_len;
		for (size_t k = 0; k < len; k++) {
			size_t at = (f->q_head + k) % HF_QUEUE;
			if (f->q_dir[at] == 2 + dir && n < max) {
				out[n++] = f->q[at];
				see_signals(s, &f->q[at]);
				f->released++;
				continue;
			}
			size_t to = (f->q_head + w++) % HF_QUEUE;
			f->q[to] = f->q[at], f->q_tick[to] = f->q_tick[at], f->q_dir[to] = f->q_dir[at];
		}
		f->q_len = w;
	}
	for (size_t i = 0; i < s->n_faults && n < max; i++) {
		hf_fault *f = &s->f[i];
		if (f->kind->seam != HF_SEAM_BUS || f->dir != dir)
			continue;   /* (bus.bitrate, dir 2, above) */
		while (f->q_len && f->q_tick[f->q_head] <= tick && n < max) {
			out[n] = f->q[f->q_head];
			see_signals(s, &out[n]);
			n++;
			f->released++;
			f->q_head = (f->q_head + 1) % HF_QUEUE, f->q_len--;
		}
		if (!dir || !f->active)
			continue;
		if (!strcmp(f->kind->name, "bus.babble")) {
			f->babble_acc += f->p[0] * s->dt_s;
			while (f->babble_acc >= 1 && n < max) {
				f->babble_acc -= 1;
				can_msg m = {.id = f->match_id, .flags = f->match_ext ? CAN_MSG_EFF : 0,
					     .len = (uint8_t)f->p[1]};
				memset(m.data, (int)f->p[2], m.len);
				out[n++] = m;
				f->added++;
			}
			if (f->babble_acc >= 1)   /* more than a tick holds: the rest is lost */
				f->queue_full += (uint64_t)f->babble_acc, f->babble_acc -= floor(f->babble_acc);
		} else if (!strcmp(f->kind->name, "bus.inject") && !f->injected) {
			f->injected = 1;
			for (int k = 0; k < (int)f->p[0] && n < max; k++) {
				can_msg m = {.id = f->match_id, .len = (uint8_t)f->p[1]};
				m.flags = f->p[3] > 0.5 ? CAN_MSG_ERR : f->match_ext ? CAN_MSG_EFF : 0;
				memset(m.data, (int)f->p[2], m.len);
				out[n++] = m;
				f->added++;
			}
		}
	}
	return n;
}

/* The frames other faults hand in, through an emulated link that is down:
 * lost there, and counted by it. */
static size_t link_filter(hf_scenario *s, size_t n)
{
	for (size_t i = 0; i < s->n_faults && n && !s->link_real; i++) {
		hf_fault *f = &s->f[i];
		if (f->dir == 3 && f->active) {
			f->hit += n, f->dropped += n;
			return 0;
		}
	}
	return n;
}

static size_t h_rx_extra(void *ctx, int64_t tick, can_msg *out, size_t max)
{
	return link_filter(ctx, release(ctx, 0, tick, out, max));
}

static size_t h_tx_extra(void *ctx, int64_t tick, can_msg *out, size_t max)
{
	return link_filter(ctx, release(ctx, 1, tick, out, max));
}

static void h_inputs(void *ctx, int64_t tick, double *u, size_t n)
{
	hf_scenario *s = ctx;
	(void)tick;
	for (size_t i = 0; i < s->n_faults; i++) {
		hf_fault *f = &s->f[i];
		if (f->kind->seam != HF_SEAM_INPUTS || f->port < 0 || (size_t)f->port >= n)
			continue;
		double *x = &u[f->port];
		const char *k = f->kind->name + 9;
		f->acted = f->active;
		if (!f->active) {
			f->have_last = 0;
			continue;
		}
		f->ticks_active++;
		if (!strcmp(k, "open_circuit"))
			*x = 0;   /* COAST */
		else if (!strcmp(k, "short"))
			*x = 2;   /* BRAKE */
		else if (!strcmp(k, "voltage_limit"))
			*x = fmax(-f->p[0], fmin(f->p[0], *x));
		else if (!strcmp(k, "servo_jam"))
			*x = f->held;
		else if (!strcmp(k, "servo_slow")) {
			double step = f->p[0] * s->dt_s;
			if (f->have_last)
				*x = fmax(f->last_u - step, fmin(f->last_u + step, *x));
			f->last_u = *x, f->have_last = 1;
		} else if (!strcmp(k, "backlash")) {
			double w = 0.5 * f->p[0];
			if (f->have_last)
				*x = fmax(*x - w, fmin(*x + w, f->last_u));
			f->last_u = *x, f->have_last = 1;
		}
	}
	for (size_t i = 0; i < s->n_in && i < n; i++)
		s->slot[2 * s->n_out + i] = u[i];
}

static void h_outputs(void *ctx, int64_t tick, double *y, size_t n)
{
	hf_scenario *s = ctx;
	s->tick = tick;
	for (size_t i = 0; i < s->n_out && i < n; i++)
		s->slot[s->n_out + i] = y[i];
	s->slot[2 * s->n_out + s->n_in] = (double)tick * s->dt_s;
	triggers(s, tick);
	for (size_t i = 0; i < s->n_faults; i++) {
		hf_fault *f = &s->f[i];
		if (f->kind->seam != HF_SEAM_INPUTS && f->kind->seam != HF_SEAM_PARAMS)
			f->acted = f->active;
		if (f->kind->seam == HF_SEAM_BUS && f->active)
			f->ticks_active++;
		if (f->kind->seam != HF_SEAM_OUTPUTS || !f->active || f->port < 0 || (size_t)f->port >= n)
			continue;
		f->ticks_active++;
		double *x = &y[f->port];
		const char *k = f->kind->name;
		double el = (double)(tick - f->on_tick) * s->dt_s;
		if (!strcmp(k, "sensor.stuck"))
			*x = f->held;
		else if (!strcmp(k, "sensor.bias"))
			*x += f->p[0];
		else if (!strcmp(k, "sensor.drift"))
			*x += f->p[0] * el;
		else if (!strcmp(k, "sensor.scale"))
			*x *= f->p[0];
		else if (!strcmp(k, "sensor.noise"))
			*x += f->p[0] * rng_gauss(&f->rng);
		else if (!strcmp(k, "sensor.quantize"))
			*x = f->p[0] * nearbyint(*x / f->p[0]);
		else if (!strcmp(k, "sensor.spike")) {
			if (rng_u(&f->rng) < f->p[0])
				*x += (rng_u(&f->rng) < 0.5 ? -1 : 1) * f->p[1], f->hit++;
		} else if (!strcmp(k, "sensor.nan"))
			*x = NAN;
		else if (!strcmp(k, "actuator.encoder_loss")) {
			*x = f->held;
			if (f->port2 >= 0 && (size_t)f->port2 < n)
				y[f->port2] = 0;
		} else if (!strcmp(k, "actuator.encoder_miscount")) {
			double sgn = f->p[1] > 0.5 ? -1 : 1;
			*x = f->base + sgn * (1 - f->p[0]) * (*x - f->base);
			if (f->port2 >= 0 && (size_t)f->port2 < n)
				y[f->port2] *= sgn * (1 - f->p[0]);
		}
	}
	for (size_t i = 0; i < s->n_out && i < n; i++)
		s->slot[i] = y[i];
	judge(s, tick);
}

static void h_params(void *ctx, int64_t tick, void *plant)
{
	hf_scenario *s = ctx;
	const hil_plant_ops *ops = s->c->ops;
	(void)tick;
	for (size_t i = 0; i < s->n_faults; i++) {
		hf_fault *f = &s->f[i];
		if (f->kind->seam != HF_SEAM_PARAMS)
			continue;
		if (f->n_xp) {   /* the plant's own fault parameters */
			f->acted = f->active;
			if (f->active && !f->p_applied) {
				for (int j = 0; j < f->n_xp; j++)
					if (ops->get_param(plant, f->xp[j], &f->xp_saved[j]))
						f->xp_saved[j] = 0;
				f->p_saved = f->xp_saved[0];
				f->p_applied = 1;
			}
			if (f->active) {
				f->ticks_active++;
				int cur = !strcmp(f->kind->name, "plant.current");
				if (cur && f->p[3] > 0) {   /* gusts: first-order Gauss-Markov */
					double a = exp(-s->dt_s / f->p[4]), b = sqrt(1 - a * a) * f->p[3];
					for (int j = 0; j < 2; j++)
						f->gust[j] = a * f->gust[j] + b * rng_gauss(&f->rng);
				}
				for (int j = 0; j < f->n_xp; j++) {
					double v = f->kind->n_params ? f->p[j] : 1;
					if (cur)
						v = fmax(-5, fmin(5, v + f->gust[j]));
					if (ops->set_param(plant, f->xp[j], v))
						f->p_refused++;
					else if (j == 0)
						f->p_last = v;
				}
			} else if (f->p_applied) {
				f->p_applied = 0;
				memset(f->gust, 0, sizeof f->gust);
				for (int j = 0; j < f->n_xp; j++)
					ops->set_param(plant, f->xp[j], f->xp_saved[j]);
			}
			continue;
		}
		int ramp = strcmp(f->kind->name, "plant.param") != 0;
		f->acted = f->active;
		if (f->active && !f->p_applied) {
			if (ops->get_param(plant, f->param, &f->p_saved))
				f->p_saved = NAN;
			f->p_applied = 1;
		}
		if (f->active) {
			f->ticks_active++;
			double v = ramp ? f->p_saved + (f->kind->name[6] == 'l' ? -f->p[0] : f->p[0]) *
							      (double)(f->ticks_active) * s->dt_s
					: f->p[0];
			if (ramp && !isnan(f->p_lo) && (v < f->p_lo || v > f->p_hi)) {
				v = fmax(f->p_lo, fmin(f->p_hi, v));   /* held at its range's end */
				f->p_refused++;
			}
			if (ops->set_param(plant, f->param, v))
				f->p_refused++;
			else
				f->p_last = v;
		} else if (f->p_applied) {
			f->p_applied = 0;
			if (!ramp && isfinite(f->p_saved))
				ops->set_param(plant, f->param, f->p_saved);
		}
	}
}

static int h_next_event(void *ctx, int64_t *tick, int *arg)
{
	hf_scenario *s = ctx;
	if (s->ev_i == s->ev_n) {
		s->ev_i = s->ev_n = 0;
		return 0;
	}
	*tick = s->ev_tick[s->ev_i], *arg = s->ev_arg[s->ev_i];
	s->ev_i++;
	return 1;
}

void hf_on_event(hf_scenario *s, int64_t tick, int kind, const char *what)
{
	(void)tick;
	for (size_t i = 0; i < s->n_faults; i++) {
		hf_fault *f = &s->f[i];
		if (f->trig == HF_TRIG_EVENT && f->ev_kind == kind &&
		    (!f->ev_what[0] || (what && !strcmp(what, f->ev_what))))
			f->ev_seen++;
	}
}

void hf_hooks(hf_scenario *s, hil_faults *h)
{
	memset(h, 0, sizeof *h);
	h->ctx = s;
	h->rx_frame = h_rx_frame;
	h->tx_frame = h_tx_frame;
	h->inputs = h_inputs;
	h->outputs = h_outputs;
	h->params = h_params;
	h->rx_extra = h_rx_extra;
	h->tx_extra = h_tx_extra;
	h->next_event = h_next_event;
	h->names = s->names;
	h->n_names = 2 * s->n_faults;
	for (size_t i = 0; i < s->n_expect; i++) {
		s->e[i].window_end = -1;
		s->e[i].margin = NAN;
	}
}

/* -------------------------------------------------------------- verdict */

int hf_finish(hf_scenario *s, const hil_stats *st, int valid, const char *invalid_why)
{
	(void)st;
	double end_s = (double)s->tick * s->dt_s;
	int failed = 0;
	for (size_t i = 0; i < s->n_expect; i++) {
		hf_expect *e = &s->e[i];
		if (e->kind == HF_EXP_WITHIN && e->window_end >= 0) {
			e->decided = 1, e->ok = 0, e->t_s = end_s;
			snprintf(e->why, sizeof e->why, "the run ended %.3f s after %s came on, before it held",
				 end_s - (double)e->window_start * s->dt_s, s->f[e->after].name);
		}
		if (!e->decided) {
			if (e->kind == HF_EXP_ALWAYS || e->kind == HF_EXP_NEVER) {
				e->ok = e->ticks_judged > 0;
				e->t_s = end_s;
				snprintf(e->why, sizeof e->why, e->ok ? "held over %lld ticks"
								     : "never judged: its signals never came",
					 (long long)e->ticks_judged);
			} else if (e->kind == HF_EXP_EVENTUALLY) {
				e->ok = 0, e->t_s = end_s;
				snprintf(e->why, sizeof e->why, "never held (closest %g)", e->margin);
			} else {
				e->ok = 0, e->t_s = end_s;
				snprintf(e->why, sizeof e->why, "%s never came on", s->f[e->after].name);
			}
			e->decided = 1;
		} else if (e->kind == HF_EXP_WITHIN && e->ok) {
			snprintf(e->why, sizeof e->why, "after %d of %d activations, worst %.0f ms", e->n_met,
				 e->n_windows, 1e3 * e->worst_latency_s);
		}
		if (!valid) {
			e->ok = 0;
			snprintf(e->why, sizeof e->why, "not judged: %s", invalid_why ? invalid_why : "not a valid run");
		}
		failed += !e->ok;
	}
	return failed;
}

static const char *kind_word(int k)
{
	static const char *const w[] = {"within", "always", "never", "eventually"};
	return w[k];
}

void hf_report(const hf_scenario *s, FILE *f)
{
	fprintf(f, "faults:\n");
	for (size_t i = 0; i < s->n_faults; i++) {
		const hf_fault *x = &s->f[i];
		fprintf(f, "  %-16s %-24s on %d time%s", x->name, x->kind->name, x->n_on, x->n_on == 1 ? "" : "s");
		if (x->dir == 2)
			fprintf(f, ", frames: %llu on the bus, %llu crossed, %llu lost to a full queue; bus load "
				   "%.1f %% of the run, busy %llu ticks, the longest wait %lld ticks",
				(unsigned long long)x->hit, (unsigned long long)x->released,
				(unsigned long long)x->queue_full,
				100.0 * (double)x->bits_sent / (x->p[0] * (double)x->ticks_active * s->dt_s + 1e-12),
				(unsigned long long)x->busy_ticks, (long long)x->max_wait_ticks);
		if (x->dir == 2 && x->q_len)
			fprintf(f, "; %zu still waiting when the run ended", x->q_len);
		if (x->dir == 2)
			;
		else if (x->kind->seam == HF_SEAM_BUS)
			fprintf(f, ", frames: %llu matched, %llu dropped, %llu corrupted, %llu delayed, %llu "
				   "duplicated, %llu overtook, %llu released, %llu added, %llu lost to a full queue",
				(unsigned long long)x->hit, (unsigned long long)x->dropped,
				(unsigned long long)x->corrupted, (unsigned long long)x->delayed,
				(unsigned long long)x->duplicated, (unsigned long long)x->reordered,
				(unsigned long long)x->released, (unsigned long long)x->added,
				(unsigned long long)x->queue_full);
		else if (x->kind->seam == HF_SEAM_PARAMS)
			fprintf(f, ", %llu ticks active, %s from %.6g, %llu ticks held at its range's end",
				(unsigned long long)x->ticks_active, x->param, x->p_saved,
				(unsigned long long)x->p_refused);
		else
			fprintf(f, ", %llu ticks active", (unsigned long long)x->ticks_active);
		fputc('\n', f);
	}
	fprintf(f, " #  %-64s %-7s %-8s %s\n", "expectation", "verdict", "t [s]", "margin; why");
	for (size_t i = 0; i < s->n_expect; i++) {
		const hf_expect *e = &s->e[i];
		char m[64] = "";
		if (e->kind == HF_EXP_WITHIN && e->ok)
			snprintf(m, sizeof m, "%.0f ms to spare; ", 1e3 * e->margin);
		else if ((e->kind == HF_EXP_ALWAYS || e->kind == HF_EXP_NEVER) && !isnan(e->margin))
			snprintf(m, sizeof m, "least margin %.4g at %.3f s; ", e->margin, e->margin_t_s);
		fprintf(f, "%2zu  %-64.64s %-7s %-8.3f %s%s\n", i + 1, e->name, e->ok ? "PASS" : "FAIL", e->t_s,
			m, e->why);
	}
}

static void jnum(FILE *f, double v)
{
	if (isfinite(v))
		fprintf(f, "%.9g", v);
	else
		fputs("null", f);
}

void hf_json(const hf_scenario *s, const hil_stats *st, int valid, FILE *f)
{
	int failed = 0;
	for (size_t i = 0; i < s->n_expect; i++)
		failed += !s->e[i].ok;
	fprintf(f, "{\"scenario\": ");
	hil_json_str(f, s->name);
	fprintf(f, ", \"file\": ");
	hil_json_str(f, s->path);
	fprintf(f, ", \"verdict\": \"%s\", \"valid\": %s, \"seed\": %llu, \"duration_s\": ",
		!valid ? "invalid" : failed ? "fail" : "pass", valid ? "true" : "false",
		(unsigned long long)s->seed);
	jnum(f, s->duration_s);
	fprintf(f, ",\n \"faults\": [");
	for (size_t i = 0; i < s->n_faults; i++) {
		const hf_fault *x = &s->f[i];
		fprintf(f, "%s\n  {\"name\": ", i ? "," : "");
		hil_json_str(f, x->name);
		fprintf(f, ", \"kind\": \"%s\", \"activations\": %d, \"matched\": %llu, \"dropped\": %llu, "
			   "\"corrupted\": %llu, \"delayed\": %llu, \"duplicated\": %llu, \"released\": %llu, "
			   "\"added\": %llu, \"queue_full\": %llu, \"ticks_active\": %llu, \"waiting_at_end\": %zu, "
			   "\"bus_bits\": %llu, \"max_wait_ticks\": %lld, \"overtook\": %llu",
			x->kind->name, x->n_on, (unsigned long long)x->hit, (unsigned long long)x->dropped,
			(unsigned long long)x->corrupted, (unsigned long long)x->delayed,
			(unsigned long long)x->duplicated, (unsigned long long)x->released,
			(unsigned long long)x->added, (unsigned long long)x->queue_full,
			(unsigned long long)x->ticks_active, x->kind->seam == HF_SEAM_BUS ? x->q_len : 0,
			(unsigned long long)x->bits_sent, (long long)x->max_wait_ticks,
			(unsigned long long)x->reordered);
		if (x->kind->seam == HF_SEAM_PARAMS) {
			fprintf(f, ", \"param\": ");
			hil_json_str(f, x->param);
			fprintf(f, ", \"param_before\": ");
			jnum(f, x->p_saved);
			fprintf(f, ", \"param_last\": ");
			jnum(f, x->p_last);
		}
		if (x->n_xp) {   /* the plant's fault parameters it set */
			fprintf(f, ", \"plant_params\": [");
			for (int j = 0; j < x->n_xp; j++) {
				fprintf(f, "%s", j ? ", " : "");
				hil_json_str(f, x->xp[j]);
			}
			fputc(']', f);
		}
		fputc('}', f);
	}
	fprintf(f, "],\n \"expectations\": [");
	for (size_t i = 0; i < s->n_expect; i++) {
		const hf_expect *e = &s->e[i];
		fprintf(f, "%s\n  {\"name\": ", i ? "," : "");
		hil_json_str(f, e->name);
		fprintf(f, ", \"kind\": \"%s\", \"predicate\": ", kind_word(e->kind));
		hil_json_str(f, e->pred.text);
		fprintf(f, ", \"ok\": %s, \"t_s\": ", e->ok ? "true" : "false");
		jnum(f, e->t_s);
		fprintf(f, ", \"margin\": ");
		jnum(f, e->margin);
		fprintf(f, ", \"margin_t_s\": ");
		jnum(f, e->margin_t_s);
		if (e->kind == HF_EXP_WITHIN) {
			fprintf(f, ", \"activations\": %d, \"met\": %d, \"worst_latency_s\": ", e->n_windows, e->n_met);
			jnum(f, e->n_met ? e->worst_latency_s : NAN);
		}
		fprintf(f, ", \"why\": ");
		hil_json_str(f, e->why);
		fputc('}', f);
	}
	fprintf(f, "],\n \"frames\": {\"rx\": %llu, \"applied\": %llu, \"rejected\": %llu, "
		   "\"rx_fault_dropped\": %llu, \"rx_fault_added\": %llu, \"after_end\": %llu, "
		   "\"overflow\": %llu, \"tx\": %llu, \"tx_fault_dropped\": %llu, \"tx_fault_added\": %llu, "
		   "\"tx_encode_errors\": %llu}, \"fault_events\": %llu, \"fault_events_lost\": %llu}\n",
		(unsigned long long)st->rx_frames, (unsigned long long)st->rx_applied,
		(unsigned long long)(st->rejects[0] + st->rejects[1] + st->rejects[2] + st->rejects[3] +
				     st->rejects[4] + st->rejects[5]),
		(unsigned long long)st->rx_fault_dropped, (unsigned long long)st->rx_fault_added,
		(unsigned long long)st->rx_after_end, (unsigned long long)st->rx_overflow,
		(unsigned long long)st->tx_frames, (unsigned long long)st->tx_fault_dropped,
		(unsigned long long)st->tx_fault_added, (unsigned long long)st->tx_encode_errors,
		(unsigned long long)st->fault_events, (unsigned long long)s->ev_lost);
}

void hf_json_activations(const hf_scenario *s, FILE *f)
{
	fputc('[', f);
	for (size_t i = 0; i < s->n_act; i++) {
		fprintf(f, "%s{\"tick\": %lld, \"t_s\": ", i ? ", " : "", (long long)s->act_tick[i]);
		jnum(f, (double)s->act_tick[i] * s->dt_s);
		fprintf(f, ", \"what\": ");
		hil_json_str(f, s->names[s->act_arg[i]]);
		fputc('}', f);
	}
	fputc(']', f);
}

static void xml(FILE *f, const char *s)
{
	for (; *s; s++) {
		switch (*s) {
		case '<': fputs("&lt;", f); break;
		case '>': fputs("&gt;", f); break;
		case '&': fputs("&amp;", f); break;
		case '"': fputs("&quot;", f); break;
		default:
			if ((unsigned char)*s >= 0x20 || *s == '\t')
				fputc(*s, f);
		}
	}
}

void hf_junit_suite(const hf_scenario *s, int valid, const char *invalid_why, double wall_s, FILE *f)
{
	int failed = !valid;
	for (size_t i = 0; i < s->n_expect; i++)
		failed += !s->e[i].ok;
	fprintf(f, "  <testsuite name=\"");
	xml(f, s->name);
	fprintf(f, "\" tests=\"%zu\" failures=\"%d\" errors=\"0\" time=\"%.3f\">\n", s->n_expect + 1, failed,
		wall_s);
	fprintf(f, "    <testcase classname=\"");
	xml(f, s->name);
	fprintf(f, "\" name=\"a valid run\" time=\"%.3f\">", wall_s);
	if (!valid) {
		fprintf(f, "<failure message=\"");
		xml(f, invalid_why ? invalid_why : "not a valid run");
		fprintf(f, "\"/>");
	}
	fprintf(f, "</testcase>\n");
	for (size_t i = 0; i < s->n_expect; i++) {
		const hf_expect *e = &s->e[i];
		fprintf(f, "    <testcase classname=\"");
		xml(f, s->name);
		fprintf(f, "\" name=\"");
		xml(f, e->name);
		fprintf(f, "\" time=\"0\">");
		if (!e->ok) {
			fprintf(f, "<failure message=\"");
			xml(f, e->why);
			fprintf(f, "\">%s at line %d of ", kind_word(e->kind), e->line);
			xml(f, s->path);
			fprintf(f, "</failure>");
		} else {
			fprintf(f, "<system-out>");
			xml(f, e->why);
			fprintf(f, "</system-out>");
		}
		fprintf(f, "</testcase>\n");
	}
	fprintf(f, "  </testsuite>\n");
}
