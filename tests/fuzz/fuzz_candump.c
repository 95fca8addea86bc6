/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * fuzz_candump.c - the candump -L reader on any line; a line it takes is
 * written again and must read back as the same frame.
 */
#include "can.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	char line[2048];
	if (size >= sizeof line)
		size = sizeof line - 1;
	memcpy(line, data, size);
	line[size] = 0;
	can_msg f, g;
	char iface[32], iface2[32];
	can_diag d;
	memset(&f, 0, sizeof f);
	if (can_log_parse(line, &f, iface, sizeof iface, &d) != 0)
		return 0;
	char out[512];
	if (can_log_format(&f, iface[0] ? iface : "can0", out, sizeof out) < 0)
		return 0;
	memset(&g, 0, sizeof g);
	if (can_log_parse(out, &g, iface2, sizeof iface2, &d) != 0)
		abort(); /* what it wrote, it must read */
	if (g.id != f.id || g.len != f.len || (g.flags & ~0u) != (f.flags & ~0u) ||
	    (!(f.flags & CAN_MSG_RTR) && memcmp(g.data, f.data, f.len)))
		abort();
	if (f.t_ns >= 0 && g.t_ns / 1000 != f.t_ns / 1000) /* the log keeps microseconds */
		abort();
	return 0;
}
