/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * test_log.c - the candump -L format both ways: every kind of frame is
 * written as can-utils writes it and read back identically; malformed
 * lines are refused at the right column.
 */
#include "can.h"

#include <stdio.h>
#include <string.h>

#include "../check.h"

static int same(const can_msg *a, const can_msg *b)
{
	return a->t_ns == b->t_ns && a->id == b->id && a->flags == b->flags && a->len == b->len &&
	       (a->flags & CAN_MSG_RTR || !memcmp(a->data, b->data, a->len));
}

/* line -> frame -> line must give back the very same text. */
static void round_trip(const char *line)
{
	can_msg f;
	char iface[32], out[256];
	can_diag d = {0};
	int rc = can_log_parse(line, &f, iface, sizeof iface, &d);
	CHECK(rc == 0, "'%s' refused at col %d: %s", line, d.col, d.msg);
	if (rc)
		return;
	can_log_format(&f, iface, out, sizeof out);
	CHECK(!strcmp(out, line), "'%s' came back as '%s'", line, out);
	can_msg g;
	can_log_parse(out, &g, iface, sizeof iface, &d);
	CHECK(same(&f, &g), "'%s' frame differs after a round trip", line);
}

static void refused(const char *line, int col, const char *words)
{
	can_msg f;
	char iface[32];
	can_diag d = {0};
	int rc = can_log_parse(line, &f, iface, sizeof iface, &d);
	CHECK(rc != 0, "'%s' accepted", line);
	CHECK(rc == 0 || (d.col == col && strstr(d.msg, words)), "'%s': col %d '%s', want col %d '%s'",
	      line, d.col, d.msg, col, words);
}

int main(void)
{
	round_trip("(1699999999.123456) vcan0 123#DEADBEEF");
	round_trip("(0.000001) can0 7FF#");
	round_trip("(1.000000) vcan1 1F334455#1122334455667788");
	round_trip("(12.500000) vcan0 123#R");
	round_trip("(12.500000) vcan0 123#R4");
	round_trip("(12.500000) vcan0 00000123#R8");
	round_trip("(3.000000) vcan0 123##0");
	round_trip("(3.000000) vcan0 123##311223344");
	round_trip("(3.000000) vcan0 1ABCDEF0##1000102030405060708090A0B");
	round_trip("(3.000000) vcan0 20000040#0000000000000000");
	/* 64-byte FD frame */
	char big[300] = "(4.000000) vcan0 456##1";
	for (int i = 0; i < 64; i++)
		sprintf(big + strlen(big), "%02X", i);
	round_trip(big);

	/* readers' conveniences: bare frames, dots, lower case, nanoseconds */
	can_msg f;
	can_diag d;
	char iface[32];
	CHECK(can_frame_parse("123#11.22.33", &f, &d) == 0 && f.len == 3 && f.data[2] == 0x33, "dots");
	CHECK(can_log_parse("(5.123456789) can0 1ab#ff", &f, iface, sizeof iface, &d) == 0 &&
		      f.t_ns == 5123456789LL && f.id == 0x1AB && f.data[0] == 0xFF && !strcmp(iface, "can0"),
	      "lower case and ns stamp");
	CHECK(can_log_parse("7FF#00", &f, iface, sizeof iface, &d) == 0 && f.t_ns == -1 && !iface[0],
	      "no stamp, no iface");
	CHECK(can_log_parse("(1.0) vcan0 123#1122334455667788_C", &f, iface, sizeof iface, &d) == 0 &&
		      f.len == 8, "raw DLC suffix");

	refused("(1.0) vcan0 12#00", 13, "3 hex digits");
	refused("(1.0) vcan0 800#00", 13, "above 7FF");
	refused("(1.0) vcan0 123#0", 18, "hex data");
	refused("(1.0) vcan0 123#GG", 17, "hex data");
	refused("(1.0) vcan0 123#001122334455667788", 33, "more than 8");
	refused("(1.0) vcan0 123##9", 18, "flags nibble");
	round_trip("(3.000000) vcan0 123##7AA");
	refused("(1.0) vcan0 123##0112233445566778899", 37, "not a CAN FD length");
	refused("(1.x) vcan0 123#00", 1, "time stamp");
	refused("(1.0) vcan0 123#00 junk", 20, "unexpected text");
	refused("(1.0) vcan0", 7, "CAN id");
	refused("(1.0) vcan0 ", 13, "expected a frame");
	return check_done("test_log");
}
