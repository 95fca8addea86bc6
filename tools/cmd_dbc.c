/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * cmd_dbc.c - `hil dbc list|encode|decode`: the catalog from the command
 * line, in the manner of cantools, with candump's notation for frames.
 */
#include "can.h"
#include "hil.h"
#include "hil_cmd.h"

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static int wants_help(int argc, char **argv)
{
	for (int i = 1; i < argc; i++)
		if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h"))
			return 1;
	return 0;
}

static int load(const char *path, can_dbc **dbc)
{
	can_diag d;
	int rc = can_dbc_load(path, dbc, &d);
	if (rc) {
		can_diag_print(&d, stderr);
		/* a file the user named that is not a catalog, or cannot be read
		 * as one, is bad input; only running out of memory is not */
		return rc == -ENOMEM ? HIL_EXIT_RUNTIME : HIL_EXIT_BADINPUT;
	}
	return 0;
}


/* Decimals that show one step of the signal's resolution. */
static int decimals(const can_sigdef *s)
{
	if (s->valtype != CAN_VAL_INT)
		return -1;
	double f = fabs(s->factor);
	int d = 0;
	while (d < 9 && fabs(f * pow(10, d) - nearbyint(f * pow(10, d))) > 1e-9)
		d++;
	return d;
}

static void print_value(FILE *f, const can_sigdef *s, double v)
{
	int d = decimals(s);
	if (d < 0)
		fprintf(f, "%.9g", v);
	else
		fprintf(f, "%.*f", d, v);
}

/* ---------------------------------------------------------------- list */

static const char list_help[] =
	"usage: hil dbc list FILE.dbc [--json]\n"
	"\n"
	"Lists every message of a DBC catalog (id, name, length, cycle time,\n"
	"transmitter) and its signals: layout as start|length@order (1 Intel,\n"
	"0 Motorola) with +/- for unsigned/signed, scaling (factor, offset),\n"
	"range [min|max], unit, receivers, multiplexing and value tables.\n"
	"\n"
	"  --json   one JSON document with the same content\n"
	"\n"
	"example:  hil dbc list configs/manta.dbc\n";

static void list_sig_text(const can_sigdef *s)
{
	char mux[16] = "";
	if (s->mux == CAN_MUX_SWITCH)
		snprintf(mux, sizeof mux, " M");
	else if (s->mux == CAN_MUX_MUXED)
		snprintf(mux, sizeof mux, " m%u", s->mux_val);
	printf("    %-22s %3u|%-2u@%d%c%s (%.10g,%.10g) [%.10g|%.10g] \"%s\" -> %s%s\n", s->name, s->start, s->len,
	       s->big_endian ? 0 : 1, s->is_signed ? '-' : '+',
	       s->valtype == CAN_VAL_FLOAT32 ? " float32" : s->valtype == CAN_VAL_FLOAT64 ? " float64" : "",
	       s->factor, s->offset, s->min, s->max, s->unit, s->receivers, mux);
	for (size_t k = 0; k < s->n_vals; k++)
		printf("        %lld = %s\n", (long long)s->vals[k].value, s->vals[k].desc);
	if (s->comment)
		printf("        # %s\n", s->comment);
}

static void list_text(const can_dbc *dbc)
{
	for (size_t i = 0; i < can_dbc_n_msgs(dbc); i++) {
		const can_msgdef *m = can_dbc_msg(dbc, i);
		char cyc[32] = "event";
		if (m->cycle_ms > 0)
			snprintf(cyc, sizeof cyc, "%d ms", m->cycle_ms);
		printf("%s 0x%0*X %s  %u bytes  %s  from %s\n", m->ext ? "ext" : "std", m->ext ? 8 : 3,
		       m->id, m->name, m->dlc, cyc, m->transmitter);
		if (m->comment)
			printf("    # %s\n", m->comment);
		for (size_t j = 0; j < m->n_sigs; j++)
			list_sig_text(&m->sigs[j]);
	}
}

static void list_sig_json(const can_sigdef *s)
{
	printf("{\"name\":");
	hil_json_str(stdout, s->name);
	printf(",\"start\":%u,\"length\":%u,\"byte_order\":\"%s\",\"signed\":%s,\"type\":\"%s\","
	       "\"factor\":%.17g,\"offset\":%.17g,\"min\":%.17g,\"max\":%.17g,\"unit\":",
	       s->start, s->len, s->big_endian ? "motorola" : "intel", s->is_signed ? "true" : "false",
	       s->valtype == CAN_VAL_FLOAT32 ? "float32" : s->valtype == CAN_VAL_FLOAT64 ? "float64" : "int",
	       s->factor, s->offset, s->min, s->max);
	hil_json_str(stdout, s->unit);
	printf(",\"receivers\":");
	hil_json_str(stdout, s->receivers);
	if (s->mux == CAN_MUX_SWITCH)
		printf(",\"multiplexor\":true");
	else if (s->mux == CAN_MUX_MUXED)
		printf(",\"multiplexed_by\":%u", s->mux_val);
	if (s->comment) {
		printf(",\"comment\":");
		hil_json_str(stdout, s->comment);
	}
	if (s->n_vals) {
		printf(",\"values\":{");
		for (size_t k = 0; k < s->n_vals; k++) {
			printf("%s\"%lld\":", k ? "," : "", (long long)s->vals[k].value);
			hil_json_str(stdout, s->vals[k].desc);
		}
		printf("}");
	}
	printf("}");
}

static void list_json(const can_dbc *dbc)
{
	printf("{\"messages\":[");
	for (size_t i = 0; i < can_dbc_n_msgs(dbc); i++) {
		const can_msgdef *m = can_dbc_msg(dbc, i);
		printf("%s{\"id\":%u,\"extended\":%s,\"name\":", i ? "," : "", m->id,
		       m->ext ? "true" : "false");
		hil_json_str(stdout, m->name);
		printf(",\"length\":%u,\"cycle_ms\":%d,\"transmitter\":", m->dlc, m->cycle_ms);
		hil_json_str(stdout, m->transmitter);
		printf(",\"signals\":[");
		for (size_t j = 0; j < m->n_sigs; j++) {
			if (j)
				printf(",");
			list_sig_json(&m->sigs[j]);
		}
		printf("]}");
	}
	printf("]}\n");
}

int cmd_dbc_list(int argc, char **argv)
{
	const char *path = NULL;
	int json = 0;
	if (wants_help(argc, argv)) {
		fputs(list_help, stdout);
		return HIL_EXIT_OK;
	}
	for (int i = 1; i < argc; i++) {
		if (!strcmp(argv[i], "--json"))
			json = 1;
		else if (argv[i][0] == '-' || path) {
			fprintf(stderr, "%s: unexpected argument '%s'\n\n%s", argv[0], argv[i], list_help);
			return HIL_EXIT_BADINPUT;
		} else
			path = argv[i];
	}
	if (!path) {
		fprintf(stderr, "%s: which DBC file?\n\n%s", argv[0], list_help);
		return HIL_EXIT_BADINPUT;
	}
	can_dbc *dbc;
	int rc = load(path, &dbc);
	if (rc)
		return rc;
	if (json)
		list_json(dbc);
	else
		list_text(dbc);
	can_dbc_free(dbc);
	return HIL_EXIT_OK;
}

/* -------------------------------------------------------------- encode */

static const char encode_help[] =
	"usage: hil dbc encode FILE.dbc MESSAGE SIGNAL=VALUE... [--clamp] [--iface IF]\n"
	"       hil dbc encode FILE.dbc --batch [--clamp] [--log-iface NAME] < SCRIPT\n"
	"\n"
	"Builds one frame of MESSAGE from physical signal values and prints it in\n"
	"candump's notation ID#HEXDATA (FD frames as ID##FDATA), ready for cansend.\n"
	"Every signal of the message must be given (for a multiplexed message: the\n"
	"multiplexor and the signals it selects).  A VALUE is a number in the\n"
	"signal's unit or a name from its value table.\n"
	"\n"
	"  --clamp      clamp out-of-range values to the signal's range (reported\n"
	"               on stderr) instead of rejecting them\n"
	"  --iface IF   also send the frame on CAN interface IF\n"
	"  --batch      read one frame per line from stdin, \"[TIME] MESSAGE SIGNAL=VALUE...\"\n"
	"               (TIME in seconds), and write a candump -L log to stdout for\n"
	"               canplayer or `hil can play`; bad lines are reported as\n"
	"               <stdin>:LINE and make the exit status 2\n"
	"  --log-iface NAME  the interface the --batch log names (default vcan0)\n"
	"\n"
	"example:  hil dbc encode configs/manta.dbc MotorCmd_L1 L1_SpeedRef=60 \\\n"
	"              L1_Mode=SPEED L1_Alive=3 L1_Tick=0\n";

/* A VALUE: a number, or a VAL_ description of s. */
static int parse_value(const can_sigdef *s, const char *txt, double *v)
{
	char *end;
	errno = 0;
	*v = strtod(txt, &end);
	if (end != txt && !*end && errno != ERANGE)
		return 0;
	for (size_t k = 0; k < s->n_vals; k++) {
		if (!strcmp(s->vals[k].desc, txt)) {
			uint64_t raw = (uint64_t)s->vals[k].value;
			*v = can_sig_raw_to_phys(s, raw);
			return 0;
		}
	}
	return -EINVAL;
}

static int assign(const can_msgdef *m, const char *arg, double *vals, uint8_t *given, const char *me)
{
	const char *eq = strchr(arg, '=');
	if (!eq) {
		fprintf(stderr, "%s: '%s' is not SIGNAL=VALUE\n", me, arg);
		return HIL_EXIT_BADINPUT;
	}
	char name[128];
	snprintf(name, sizeof name, "%.*s", (int)(eq - arg), arg);
	int i = can_msgdef_sig_index(m, name);
	if (i < 0) {
		fprintf(stderr, "%s: message %s has no signal '%s'; `hil dbc list` shows them\n", me,
			m->name, name);
		return HIL_EXIT_BADINPUT;
	}
	if (parse_value(&m->sigs[i], eq + 1, &vals[i])) {
		fprintf(stderr, "%s: signal %s: '%s' is neither a number nor a value name\n", me, name,
			eq + 1);
		return HIL_EXIT_BADINPUT;
	}
	given[i] = 1;
	return 0;
}

/* All signals active under the given multiplexor value must be present. */
static int check_given(const can_msgdef *m, const double *vals, const uint8_t *given, const char *me)
{
	uint64_t muxraw = 0;
	if (m->mux_index >= 0) {
		if (!given[m->mux_index]) {
			fprintf(stderr, "%s: give the multiplexor %s\n", me, m->sigs[m->mux_index].name);
			return HIL_EXIT_BADINPUT;
		}
		if (can_sig_phys_to_raw(&m->sigs[m->mux_index], vals[m->mux_index], CAN_RANGE_REJECT,
					&muxraw) < 0) {
			fprintf(stderr, "%s: multiplexor value out of range\n", me);
			return HIL_EXIT_BADINPUT;
		}
	}
	int missing = 0;
	for (size_t i = 0; i < m->n_sigs; i++) {
		int act = can_sig_active(m, &m->sigs[i], muxraw);
		if (act && !given[i]) {
			fprintf(stderr, "%s: missing %s=VALUE [%s]\n", me, m->sigs[i].name, m->sigs[i].unit);
			missing = 1;
		} else if (!act && given[i]) {
			fprintf(stderr, "%s: %s is not in the frame under multiplexor value %llu\n", me,
				m->sigs[i].name, (unsigned long long)muxraw);
			missing = 1;
		}
	}
	return missing ? HIL_EXIT_BADINPUT : 0;
}

static int send_on(const char *iface, const can_msg *f, const char *me)
{
	can_sock s;
	can_sock_opts o;
	can_sock_opts_default(&o);
	o.fd_frames = (f->flags & CAN_MSG_FD) != 0;
	int rc = can_sock_open(&s, iface, &o);
	if (rc) {
		fprintf(stderr, "%s: cannot open CAN interface %s: %s\n", me, iface, strerror(-rc));
		return HIL_EXIT_RUNTIME;
	}
	rc = can_sock_send(&s, f);
	can_sock_close(&s);
	if (rc != 1) {
		fprintf(stderr, "%s: send on %s failed: %s\n", me, iface, strerror(rc < 0 ? -rc : ENOBUFS));
		return HIL_EXIT_RUNTIME;
	}
	return 0;
}

static int encode_frame(const can_msgdef *m, const double *vals, int clamp, const char *me,
			can_msg *f)
{
	int bad = -1;
	int rc = can_msg_encode(m, vals, clamp ? CAN_RANGE_CLAMP : CAN_RANGE_REJECT, f, &bad);
	if (rc < 0) {
		const can_sigdef *s = &m->sigs[bad];
		if (rc == -EDOM)
			fprintf(stderr, "%s: %s: value is not a finite number\n", me, s->name);
		else
			fprintf(stderr, "%s: %s=%g is outside its range [%g|%g] %s (or its %u-bit field); "
				"--clamp clamps it\n", me, s->name, vals[bad], s->min, s->max, s->unit, s->len);
		return HIL_EXIT_BADINPUT;
	}
	if (rc > 0)
		fprintf(stderr, "%s: %d value(s) clamped to their range\n", me, rc);
	return 0;
}

/* One --batch line: "[TIME] MESSAGE SIGNAL=VALUE...". */
static int batch_line(const can_dbc *dbc, char *line, int clamp, const char *iface, double *vals,
		      uint8_t *given, const char *where)
{
	char *tokv[128];
	int n = 0;
	for (char *t = strtok(line, " \t\r\n"); t && n < 128; t = strtok(NULL, " \t\r\n"))
		tokv[n++] = t;
	if (n == 0 || tokv[0][0] == '#')
		return 0;
	int k = 0;
	char *end;
	double t_s = strtod(tokv[0], &end);
	int has_t = end != tokv[0] && !*end;
	k = has_t ? 1 : 0;
	if (k >= n) {
		fprintf(stderr, "%s: error: a time but no MESSAGE\n", where);
		return HIL_EXIT_BADINPUT;
	}
	const can_msgdef *m = can_dbc_find_name(dbc, tokv[k]);
	if (!m) {
		fprintf(stderr, "%s: error: no message '%s' in the catalog\n", where, tokv[k]);
		return HIL_EXIT_BADINPUT;
	}
	memset(given, 0, m->n_sigs);
	int rc = 0;
	for (int i = k + 1; i < n && !rc; i++)
		rc = assign(m, tokv[i], vals, given, where);
	if (!rc)
		rc = check_given(m, vals, given, where);
	can_msg f;
	if (!rc)
		rc = encode_frame(m, vals, clamp, where, &f);
	if (rc)
		return rc;
	f.t_ns = has_t && t_s >= 0 ? (int64_t)llround(t_s * 1e9) : 0;
	char buf[256];
	can_log_format(&f, iface, buf, sizeof buf);
	puts(buf);
	return 0;
}

static int encode_batch(const can_dbc *dbc, int clamp, const char *iface)
{
	size_t maxsig = 1;
	for (size_t i = 0; i < can_dbc_n_msgs(dbc); i++)
		if (can_dbc_msg(dbc, i)->n_sigs > maxsig)
			maxsig = can_dbc_msg(dbc, i)->n_sigs;
	double *vals = calloc(maxsig, sizeof *vals);
	uint8_t *given = calloc(maxsig, 1);
	char line[4096], where[64];
	int lineno = 0, bad = 0;
	while (vals && given && fgets(line, sizeof line, stdin)) {
		snprintf(where, sizeof where, "<stdin>:%d", ++lineno);
		bad += batch_line(dbc, line, clamp, iface, vals, given, where) != 0;
	}
	free(vals);
	free(given);
	if (bad)
		fprintf(stderr, "hil dbc encode: %d line(s) rejected\n", bad);
	return bad ? HIL_EXIT_BADINPUT : HIL_EXIT_OK;
}

int cmd_dbc_encode(int argc, char **argv)
{
	const char *pos[2] = {0}, *iface = NULL;
	const char *log_iface = "vcan0";
	int npos = 0, clamp = 0, rc, first_sig = 0, batch = 0;
	if (wants_help(argc, argv)) {
		fputs(encode_help, stdout);
		return HIL_EXIT_OK;
	}
	for (int i = 1; i < argc && !first_sig; i++) {
		if (!strcmp(argv[i], "--clamp"))
			clamp = 1;
		else if (!strcmp(argv[i], "--iface") && i + 1 < argc)
			iface = argv[++i];
		else if (!strcmp(argv[i], "--batch"))
			batch = 1;
		else if (!strcmp(argv[i], "--log-iface") && i + 1 < argc)
			log_iface = argv[++i];
		else if (argv[i][0] == '-') {
			fprintf(stderr, "%s: unknown option '%s'\n\n%s", argv[0], argv[i], encode_help);
			return HIL_EXIT_BADINPUT;
		} else if (npos < 2)
			pos[npos++] = argv[i];
		else
			first_sig = i;
	}
	if (npos < (batch ? 1 : 2) || (batch && (npos > 1 || first_sig))) {
		fprintf(stderr, "%s: give FILE.dbc and MESSAGE (or FILE.dbc --batch)\n\n%s", argv[0],
			encode_help);
		return HIL_EXIT_BADINPUT;
	}
	can_dbc *dbc;
	if ((rc = load(pos[0], &dbc)))
		return rc;
	if (batch) {
		rc = encode_batch(dbc, clamp, log_iface);
		can_dbc_free(dbc);
		return rc;
	}
	const can_msgdef *m = can_dbc_find_name(dbc, pos[1]);
	double *vals = m ? calloc(m->n_sigs + 1, sizeof *vals) : NULL;
	uint8_t *given = m ? calloc(m->n_sigs + 1, 1) : NULL;
	if (!m) {
		fprintf(stderr, "%s: %s has no message '%s'; `hil dbc list %s` shows them\n", argv[0],
			pos[0], pos[1], pos[0]);
		rc = HIL_EXIT_BADINPUT;
		goto out;
	}
	if (!vals || !given) {
		rc = HIL_EXIT_RUNTIME;
		goto out;
	}
	for (int i = first_sig ? first_sig : argc; i < argc && !rc; i++) {
		if (!strcmp(argv[i], "--clamp"))
			clamp = 1;
		else if (!strcmp(argv[i], "--iface") && i + 1 < argc)
			iface = argv[++i];
		else
			rc = assign(m, argv[i], vals, given, argv[0]);
	}
	if (!rc)
		rc = check_given(m, vals, given, argv[0]);
	can_msg f;
	if (!rc)
		rc = encode_frame(m, vals, clamp, argv[0], &f);
	if (!rc) {
		char buf[200];
		can_frame_format(&f, buf, sizeof buf);
		printf("%s\n", buf);
		if (iface)
			rc = send_on(iface, &f, argv[0]);
	}
out:
	free(vals);
	free(given);
	can_dbc_free(dbc);
	return rc;
}

/* -------------------------------------------------------------- decode */

static const char decode_help[] =
	"usage: hil dbc decode FILE.dbc [LOG|-] [--json] [--iface IF [--count N]]\n"
	"\n"
	"Decodes frames into physical signal values.  Frames come from LOG, a file\n"
	"of candump lines (`candump -L` / canplayer format, or bare ID#DATA as\n"
	"cansend takes), from standard input when LOG is '-' or absent, or live\n"
	"from CAN interface IF.  Each frame prints its time stamp, interface,\n"
	"message and signals; values outside their declared range are marked '!'.\n"
	"Frames whose id is not in the catalog print as unknown; lines that are\n"
	"not frames are reported on stderr as FILE:LINE:COL and counted, and make\n"
	"the exit status 2 once all input is read.\n"
	"\n"
	"  --json       one JSON object per frame: t, iface, id, extended, message,\n"
	"               signals (by name), labels (value-table names) and\n"
	"               out_of_range (names)\n"
	"  --iface IF   read live from interface IF (kernel time stamps)\n"
	"  --count N    with --iface: stop after N frames (default: until Ctrl-C)\n"
	"\n"
	"examples:  candump -L vcan0 | hil dbc decode configs/manta.dbc\n"
	"           hil dbc decode configs/manta.dbc run/can.log --json\n"
	"           hil dbc decode configs/fish.dbc --iface vcan0 --count 100\n";

typedef struct decode_ctx {
	const can_dbc *dbc;
	int json;
	double *vals;
	uint8_t *act;
	unsigned long n_frames, n_unknown, n_bad, n_short;
} decode_ctx;

static void print_stamp(FILE *f, int64_t t)
{
	if (t < 0)
		fprintf(f, "null");
	else
		fprintf(f, "%lld.%06lld", (long long)(t / 1000000000), (long long)(t % 1000000000 / 1000));
}

static void decode_json(decode_ctx *c, const can_msgdef *m, const can_msg *f, const char *iface)
{
	printf("{\"t\":");
	print_stamp(stdout, f->t_ns);
	printf(",\"iface\":");
	hil_json_str(stdout, iface);
	printf(",\"id\":%u,\"extended\":%s,\"message\":", f->id, (f->flags & CAN_MSG_EFF) ? "true" : "false");
	if (!m) {
		printf("null}\n");
		return;
	}
	hil_json_str(stdout, m->name);
	const char *sep = "";
	printf(",\"signals\":{");
	for (size_t i = 0; i < m->n_sigs; i++) {
		if (!c->act[i])
			continue;
		printf("%s", sep);
		hil_json_str(stdout, m->sigs[i].name);
		printf(":%.17g", c->vals[i]);
		sep = ",";
	}
	printf("},\"labels\":{");
	sep = "";
	for (size_t i = 0; i < m->n_sigs; i++) {
		const can_sigdef *s = &m->sigs[i];
		uint64_t raw;
		const char *lab;
		if (!c->act[i] || !s->n_vals || can_sig_get_raw(s, f->data, f->len, &raw))
			continue;
		int64_t sraw = (int64_t)raw;
		if (s->is_signed && s->len < 64 && (raw >> (s->len - 1) & 1))
			sraw = (int64_t)(raw | ~((1ULL << s->len) - 1));
		if (!(lab = can_sig_value_desc(s, sraw)))
			continue;
		printf("%s", sep);
		hil_json_str(stdout, s->name);
		printf(":");
		hil_json_str(stdout, lab);
		sep = ",";
	}
	printf("},\"out_of_range\":[");
	sep = "";
	for (size_t i = 0; i < m->n_sigs; i++) {
		if (c->act[i] && !can_sig_in_range(&m->sigs[i], c->vals[i])) {
			printf("%s", sep);
			hil_json_str(stdout, m->sigs[i].name);
			sep = ",";
		}
	}
	printf("]}\n");
}

static void decode_text(decode_ctx *c, const can_msgdef *m, const can_msg *f, const char *iface)
{
	char buf[200];
	can_frame_format(f, buf, sizeof buf);
	printf("(");
	print_stamp(stdout, f->t_ns);
	printf(") %s %s", iface, buf);
	if (!m) {
		printf("  unknown id\n");
		return;
	}
	printf("  %s:", m->name);
	for (size_t i = 0; i < m->n_sigs; i++) {
		if (!c->act[i])
			continue;
		printf(" %s=", m->sigs[i].name);
		print_value(stdout, &m->sigs[i], c->vals[i]);
		if (m->sigs[i].unit[0])
			printf("%s", m->sigs[i].unit);
		if (!can_sig_in_range(&m->sigs[i], c->vals[i]))
			printf("!");
	}
	printf("\n");
}

static void decode_one(decode_ctx *c, const can_msg *f, const char *iface)
{
	const can_msgdef *m = NULL;
	c->n_frames++;
	if (!(f->flags & (CAN_MSG_ERR | CAN_MSG_RTR)))
		m = can_dbc_find_id(c->dbc, f->id, (f->flags & CAN_MSG_EFF) != 0);
	if (m && can_msg_decode(m, f, c->vals, c->act) < 0) {
		c->n_short++;
		fprintf(stderr, "frame %03X: %u bytes, message %s needs %u\n", f->id, f->len, m->name, m->dlc);
		m = NULL;
	}
	if (!m)
		c->n_unknown++;
	if (c->json)
		decode_json(c, m, f, iface);
	else
		decode_text(c, m, f, iface);
}

/* Lines of candump text: each read whole (up to 1023 characters), a line
 * that is longer or holds a NUL byte refused by its number and counted. */
static int decode_stream(decode_ctx *c, FILE *in, const char *name)
{
	char line[1024];
	int lineno = 0;
	for (;;) {
		size_t n = 0;
		int ch, nul = 0, over = 0;
		while ((ch = getc(in)) != EOF && ch != '\n') {
			if (ch == 0 && !nul)
				nul = (int)n + 1;
			if (n < sizeof line - 1)
				line[n++] = (char)ch;
			else
				over = 1;
		}
		if (ch == EOF && n == 0 && !over)
			break;
		line[n] = 0;
		lineno++;
		if (over || nul) {
			if (nul)
				fprintf(stderr, "%s:%d:%d: error: a NUL byte: not a text line\n", name, lineno, nul);
			else
				fprintf(stderr, "%s:%d:1: error: line longer than %zu characters\n", name, lineno,
					sizeof line - 1);
			c->n_bad++;
			continue;
		}
		if (n && line[n - 1] == '\r')
			line[--n] = 0;
		const char *p = line;
		while (*p == ' ' || *p == '\t')
			p++;
		if (!*p || *p == '#')
			continue; /* blank lines and comments */
		can_msg f;
		char iface[32];
		can_diag d = {0};
		if (can_log_parse(line, &f, iface, sizeof iface, &d)) {
			fprintf(stderr, "%s:%d:%d: error: %s\n", name, lineno, d.col, d.msg);
			c->n_bad++;
			continue;
		}
		decode_one(c, &f, iface);
	}
	if (ferror(in)) {
		fprintf(stderr, "%s: error: read failed: %s\n", name, strerror(errno));
		c->n_bad++;
	}
	return 0;
}

static volatile sig_atomic_t stop_live;

static void on_sigint(int sig)
{
	(void)sig;
	stop_live = 1;
}

static int decode_live(decode_ctx *c, const char *iface, long count, const char *me)
{
	can_sock s;
	can_sock_opts o;
	can_sock_opts_default(&o);
	o.fd_frames = 1;
	int rc = can_sock_open(&s, iface, &o);
	if (rc) {
		fprintf(stderr, "%s: cannot open CAN interface %s: %s\n", me, iface, strerror(-rc));
		return HIL_EXIT_RUNTIME;
	}
	signal(SIGINT, on_sigint);
	signal(SIGTERM, on_sigint);
	while (!stop_live && (count <= 0 || (long)c->n_frames < count)) {
		can_msg f;
		if (can_sock_wait(&s, 200) <= 0)
			continue;
		while ((rc = can_sock_recv(&s, &f)) == 1) {
			decode_one(c, &f, iface);
			if (count > 0 && (long)c->n_frames >= count)
				break;
		}
		fflush(stdout);
		if (rc < 0)
			can_sock_check_link(&s);
	}
	if (s.st.rx_dropped)
		fprintf(stderr, "%s: the kernel dropped %llu frames (socket queue full)\n", me,
			(unsigned long long)s.st.rx_dropped);
	can_sock_close(&s);
	return 0;
}

int cmd_dbc_decode(int argc, char **argv)
{
	const char *path = NULL, *log = NULL, *iface = NULL;
	long count = 0;
	decode_ctx c = {0};
	if (wants_help(argc, argv)) {
		fputs(decode_help, stdout);
		return HIL_EXIT_OK;
	}
	for (int i = 1; i < argc; i++) {
		if (!strcmp(argv[i], "--json"))
			c.json = 1;
		else if (!strcmp(argv[i], "--iface") && i + 1 < argc)
			iface = argv[++i];
		else if (!strcmp(argv[i], "--count") && i + 1 < argc)
			count = strtol(argv[++i], NULL, 10);
		else if (argv[i][0] == '-' && argv[i][1]) {
			fprintf(stderr, "%s: unknown option '%s'\n\n%s", argv[0], argv[i], decode_help);
			return HIL_EXIT_BADINPUT;
		} else if (!path)
			path = argv[i];
		else if (!log)
			log = argv[i];
		else {
			fprintf(stderr, "%s: unexpected argument '%s'\n", argv[0], argv[i]);
			return HIL_EXIT_BADINPUT;
		}
	}
	if (!path) {
		fprintf(stderr, "%s: which DBC file?\n\n%s", argv[0], decode_help);
		return HIL_EXIT_BADINPUT;
	}
	can_dbc *dbc;
	int rc = load(path, &dbc);
	if (rc)
		return rc;
	size_t maxsig = 1;
	for (size_t i = 0; i < can_dbc_n_msgs(dbc); i++)
		if (can_dbc_msg(dbc, i)->n_sigs > maxsig)
			maxsig = can_dbc_msg(dbc, i)->n_sigs;
	c.dbc = dbc;
	c.vals = calloc(maxsig, sizeof *c.vals);
	c.act = calloc(maxsig, 1);
	if (!c.vals || !c.act) {
		rc = HIL_EXIT_RUNTIME;
	} else if (iface) {
		rc = decode_live(&c, iface, count, argv[0]);
	} else {
		FILE *in = (!log || !strcmp(log, "-")) ? stdin : fopen(log, "r");
		struct stat st;
		if (!in) {
			fprintf(stderr, "%s: cannot open %s: %s\n", argv[0], log, strerror(errno));
			rc = HIL_EXIT_BADINPUT;
		} else if (in != stdin && fstat(fileno(in), &st) == 0 && S_ISDIR(st.st_mode)) {
			fprintf(stderr, "%s: %s is a directory, not a log\n", argv[0], log);
			fclose(in);
			rc = HIL_EXIT_BADINPUT;
		} else {
			decode_stream(&c, in, in == stdin ? "<stdin>" : log);
			if (in != stdin)
				fclose(in);
		}
	}
	if (!rc && (c.n_bad || c.n_short)) {
		fprintf(stderr, "%s: %lu frames decoded; %lu lines rejected, %lu frames too short\n",
			argv[0], c.n_frames - c.n_short, c.n_bad, c.n_short);
		rc = HIL_EXIT_BADINPUT;
	}
	free(c.vals);
	free(c.act);
	can_dbc_free(dbc);
	return rc;
}
