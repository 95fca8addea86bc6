/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * test_codec.c - golden vectors for Intel, Motorola, signed, float and
 * multiplexed signals (worked out by hand from the DBC bit numbering), and
 * encode->decode identity for random in-range values on every signal of
 * the robots' catalogs.
 *
 * usage: test_codec GOLDEN.dbc CATALOG.dbc...
 */
#include "can.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../check.h"

static can_dbc *load(const char *path)
{
	can_dbc *dbc;
	can_diag d;
	if (can_dbc_load(path, &dbc, &d)) {
		can_diag_print(&d, stdout);
		exit(1);
	}
	return dbc;
}

static void hex(const uint8_t *b, size_t n, char *out)
{
	for (size_t i = 0; i < n; i++)
		sprintf(out + 2 * i, "%02X", b[i]);
}

/* Encode values (by signal order) and compare with the expected bytes;
 * then decode the expected bytes and compare with the values. */
static void golden(const can_dbc *dbc, const char *msg, const double *vals, const char *want_hex)
{
	const can_msgdef *m = can_dbc_find_name(dbc, msg);
	CHECK(m != NULL, "no message %s", msg);
	if (!m)
		return;
	can_msg f;
	int bad = -1;
	int rc = can_msg_encode(m, vals, CAN_RANGE_REJECT, &f, &bad);
	CHECK(rc == 0, "%s: encode rc %d at signal %d", msg, rc, bad);
	char got[2 * CAN_MSG_MAXLEN + 1] = "";
	hex(f.data, f.len, got);
	CHECK(!strcmp(got, want_hex), "%s: encoded %s, want %s", msg, got, want_hex);
	can_msg g = f;
	for (size_t i = 0; i < f.len; i++)
		sscanf(want_hex + 2 * i, "%2hhx", &g.data[i]);
	double out[16];
	uint8_t act[16];
	rc = can_msg_decode(m, &g, out, act);
	CHECK(rc == 0, "%s: decode rc %d", msg, rc);
	for (size_t i = 0; i < m->n_sigs; i++) {
		if (!act[i])
			continue;
		CHECK(out[i] == vals[i], "%s.%s: decoded %.17g, want %.17g", msg, m->sigs[i].name, out[i],
		      vals[i]);
	}
}

static void test_golden(const can_dbc *dbc)
{
	/* IntelU=0xABC, IntelS=-2, MotoU=0x1234, MotoS=-291 (0xEDD), MotoNib=5, Scaled=12.5 */
	golden(dbc, "Golden", (double[]){0xABC, -2, 0x1234, -291, 5, 12.5}, "BCEAFF1234EDD52D");
	/* Motorola across a byte boundary: MSB at byte0 bit3 */
	golden(dbc, "MotoCross", (double[]){0xABC}, "0ABC");
	/* IEEE floats, little and big endian */
	golden(dbc, "Floats", (double[]){1.5, -2.25}, "0000C03F000010C0");
	golden(dbc, "Double", (double[]){1.0}, "000000000000F03F");
	golden(dbc, "FloatMoto", (double[]){1.5}, "3FC00000");
	/* multiplexing: Sel 0 carries A (0.1 rpm), Sel 1 carries B (signed) */
	golden(dbc, "Muxed", (double[]){0, 100.0, NAN, 7}, "00E8030700000000");
	golden(dbc, "Muxed", (double[]){1, NAN, -1, 7}, "01FF000700000000");
	golden(dbc, "ExtFrame", (double[]){12.34}, "D204000000000000");

	const can_msgdef *m = can_dbc_find_name(dbc, "ExtFrame");
	CHECK(m && m->ext && m->id == 0x18FF0102, "extended id parsed as %x ext %d", m ? m->id : 0,
	      m ? m->ext : -1);
	m = can_dbc_find_name(dbc, "Golden");
	CHECK(m && m->cycle_ms == 20, "GenMsgCycleTime of Golden is %d", m ? m->cycle_ms : -1);
	CHECK(m && m->comment && strstr(m->comment, "golden"), "CM_ BO_ not attached");
	CHECK(m && !strcmp(m->sigs[5].unit, "degC") && !strcmp(m->sigs[5].receivers, "Rx,Tx"),
	      "unit/receivers of Scaled");
	m = can_dbc_find_name(dbc, "Muxed");
	CHECK(m && m->mux_index == 0 && m->sigs[1].mux == CAN_MUX_MUXED && m->sigs[2].mux_val == 1,
	      "multiplexing marks");
	CHECK(m && m->cycle_ms == 100, "cycle of Muxed");
	CHECK(m && m->sigs[0].n_vals == 2 && !strcmp(can_sig_value_desc(&m->sigs[0], 1), "OFFSET"),
	      "VAL_ table");
	m = can_dbc_find_name(dbc, "MotoCross");
	CHECK(m && m->cycle_ms == 0, "BA_DEF_DEF_ default cycle 0");
}

static void test_fd_and_raw(const can_dbc *dbc)
{
	const can_msgdef *m = can_dbc_find_name(dbc, "FdFrame");
	can_msg f;
	int rc = can_msg_encode(m, (double[]){0x11, 0xEE}, CAN_RANGE_REJECT, &f, NULL);
	CHECK(rc == 0 && f.len == 64 && (f.flags & CAN_MSG_FD) && f.data[0] == 0x11 && f.data[63] == 0xEE,
	      "64-byte FD frame");
	/* a 64-bit raw field round-trips exactly, both byte orders */
	can_sigdef s = {.start = 0, .len = 64, .factor = 1};
	uint8_t b[8] = {0};
	uint64_t raw = 0;
	can_sig_put_raw(&s, b, 0x0123456789ABCDEFULL);
	CHECK(b[0] == 0xEF && b[7] == 0x01, "intel 64-bit layout");
	can_sig_get_raw(&s, b, 8, &raw);
	CHECK(raw == 0x0123456789ABCDEFULL, "intel 64-bit raw %llx", (unsigned long long)raw);
	s.big_endian = 1;
	s.start = 7;
	can_sig_put_raw(&s, b, 0x0123456789ABCDEFULL);
	CHECK(b[0] == 0x01 && b[7] == 0xEF, "motorola 64-bit layout");
	can_sig_get_raw(&s, b, 8, &raw);
	CHECK(raw == 0x0123456789ABCDEFULL, "motorola 64-bit raw %llx", (unsigned long long)raw);
	/* a frame shorter than the message is refused, not read past its end */
	m = can_dbc_find_name(dbc, "Golden");
	can_msg shortf = {.id = 291, .len = 4};
	double v[8];
	uint8_t a[8];
	CHECK(can_msg_decode(m, &shortf, v, a) == -EINVAL, "short frame accepted");
}

static void test_range_policy(const can_dbc *dbc)
{
	const can_msgdef *m = can_dbc_find_name(dbc, "Golden");
	can_msg f;
	int bad = -1;
	double vals[6] = {0xABC, -2, 0x1234, -291, 5, 200.0}; /* Scaled max is 100 */
	CHECK(can_msg_encode(m, vals, CAN_RANGE_REJECT, &f, &bad) == -ERANGE && bad == 5,
	      "out of range not rejected (bad=%d)", bad);
	CHECK(can_msg_encode(m, vals, CAN_RANGE_CLAMP, &f, &bad) == 1 && f.data[7] == 0xDC,
	      "clamp gives the raw of max 100 (got %02X)", f.data[7]);
	vals[5] = NAN;
	CHECK(can_msg_encode(m, vals, CAN_RANGE_CLAMP, &f, &bad) == -EDOM && bad == 5, "NaN accepted");
	vals[5] = INFINITY;
	CHECK(can_msg_encode(m, vals, CAN_RANGE_CLAMP, &f, &bad) == -EDOM, "inf accepted");
	/* no declared range: the raw field's limits still bind */
	const can_msgdef *mc = can_dbc_find_name(dbc, "MotoCross");
	CHECK(can_msg_encode(mc, (double[]){4096}, CAN_RANGE_REJECT, &f, &bad) == -ERANGE,
	      "value past the 12-bit field accepted");
	CHECK(can_msg_encode(mc, (double[]){-1}, CAN_RANGE_CLAMP, &f, &bad) == 1 && f.data[1] == 0,
	      "negative into unsigned not clamped to 0");
	/* decode reports values outside the declared range */
	can_msg g = {.id = 291, .len = 8, .data = {0, 0, 0, 0, 0, 0, 0, 0xFF}};
	double v[8];
	uint8_t a[8];
	CHECK(can_msg_decode(m, &g, v, a) == 1 && v[5] == 117.5, "decode range count");
}

static uint64_t rng_state = 0x9E3779B97F4A7C15ULL;

static uint64_t rnd(void)
{
	rng_state ^= rng_state << 13;
	rng_state ^= rng_state >> 7;
	rng_state ^= rng_state << 17;
	return rng_state;
}

/* A random raw value whose physical value lies in the declared range. */
static double random_in_range(const can_sigdef *s)
{
	for (int tries = 0; tries < 1000; tries++) {
		uint64_t raw = rnd() & (s->len >= 64 ? ~0ULL : (1ULL << s->len) - 1);
		if (s->valtype == CAN_VAL_INT && s->len > 52)
			raw &= (1ULL << 52) - 1; /* exactly representable in a double */
		double v = can_sig_raw_to_phys(s, raw);
		if (isfinite(v) && can_sig_in_range(s, v))
			return v;
	}
	return s->min;
}

/* The top of a field wider than a double's 53 bits has no double: 2^63 - 1
 * rounds to 2^63.  It must encode as the top, never wrap to the bottom. */
static void test_wide_ints(void)
{
	static const char text[] = "VERSION \"\"\nBU_: A B\nBO_ 100 M: 8 A\n"
				   " SG_ S : 0|64@1- (1,0) [0|0] \"\" B\n"
				   "BO_ 101 N: 8 A\n SG_ S63 : 0|63@1- (1,0) [0|0] \"\" B\n"
				   "BO_ 102 U: 8 A\n SG_ U64 : 0|64@1+ (1,0) [0|0] \"\" B\n";
	can_dbc *dbc;
	can_diag d;
	CHECK(can_dbc_parse(text, sizeof text - 1, "wide.dbc", &dbc, &d) == 0, "wide.dbc: %s", d.msg);
	const can_sigdef *s64 = &can_dbc_find_name(dbc, "M")->sigs[0];
	const can_sigdef *s63 = &can_dbc_find_name(dbc, "N")->sigs[0];
	const can_sigdef *u64 = &can_dbc_find_name(dbc, "U")->sigs[0];
	uint64_t raw;
	int rc = can_sig_phys_to_raw(s64, 9223372036854775807.0, CAN_RANGE_REJECT, &raw);
	CHECK(rc == 0 && raw == 0x7fffffffffffffffULL, "S = 2^63-1: rc %d raw %016llx", rc, (unsigned long long)raw);
	rc = can_sig_phys_to_raw(s64, 1e19, CAN_RANGE_CLAMP, &raw);
	CHECK(rc == 1 && raw == 0x7fffffffffffffffULL, "S = 1e19 clamped: rc %d raw %016llx", rc,
	      (unsigned long long)raw);
	rc = can_sig_phys_to_raw(s64, -1e19, CAN_RANGE_CLAMP, &raw);
	CHECK(rc == 1 && raw == 0x8000000000000000ULL, "S = -1e19 clamped: rc %d raw %016llx", rc,
	      (unsigned long long)raw);
	CHECK(can_sig_phys_to_raw(s64, 1e19, CAN_RANGE_REJECT, &raw) == -ERANGE, "S = 1e19 not refused");
	rc = can_sig_phys_to_raw(s63, 4611686018427387903.0, CAN_RANGE_REJECT, &raw);
	CHECK(rc == 0 && raw == 0x3fffffffffffffffULL, "S63 = 2^62-1: rc %d raw %016llx", rc,
	      (unsigned long long)raw);
	rc = can_sig_phys_to_raw(u64, 18446744073709551615.0, CAN_RANGE_REJECT, &raw);
	CHECK(rc == 0 && raw == ~0ULL, "U64 = 2^64-1: rc %d raw %016llx", rc, (unsigned long long)raw);
	can_dbc_free(dbc);
	printf("ok   64- and 63-bit fields: their tops encode as the top, past them clamp to it\n");
}

static void test_identity(const char *path)
{
	can_dbc *dbc = load(path);
	size_t n_checked = 0;
	for (size_t i = 0; i < can_dbc_n_msgs(dbc); i++) {
		const can_msgdef *m = can_dbc_msg(dbc, i);
		double vals[64], out[64];
		uint8_t act[64];
		for (int round = 0; round < 200; round++) {
			for (size_t j = 0; j < m->n_sigs; j++)
				vals[j] = random_in_range(&m->sigs[j]);
			can_msg f;
			int bad = -1;
			int rc = can_msg_encode(m, vals, CAN_RANGE_REJECT, &f, &bad);
			CHECK(rc == 0, "%s %s: encode rc %d at %s", path, m->name, rc,
			      bad >= 0 ? m->sigs[bad].name : "?");
			rc = can_msg_decode(m, &f, out, act);
			CHECK(rc == 0, "%s %s: %d decoded values out of range", path, m->name, rc);
			for (size_t j = 0; j < m->n_sigs; j++) {
				double tol = fabs(m->sigs[j].factor) * 1e-6;
				CHECK(fabs(out[j] - vals[j]) <= tol, "%s %s.%s: %.17g -> %.17g", path, m->name,
				      m->sigs[j].name, vals[j], out[j]);
				n_checked++;
			}
		}
	}
	printf("ok   %s: %zu encode->decode identities over %zu messages\n", path, n_checked,
	       can_dbc_n_msgs(dbc));
	can_dbc_free(dbc);
}

int main(int argc, char **argv)
{
	if (argc < 2) {
		printf("usage: test_codec GOLDEN.dbc [CATALOG.dbc...]\n");
		return 2;
	}
	can_dbc *g = load(argv[1]);
	test_golden(g);
	test_fd_and_raw(g);
	test_range_policy(g);
	test_wide_ints();
	can_dbc_free(g);
	for (int i = 2; i < argc; i++)
		test_identity(argv[i]);
	return check_done("test_codec");
}
