/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * bench_dbc.c - how long a large catalog takes to parse and check: N
 * messages of two signals each (standard ids, then extended), a cycle
 * attribute and a comment on every seventh.  Prints the size and the time;
 * a benchmark, not a test.
 *
 * usage: bench_dbc [N]   (default 80000)
 */
#include "can.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now_s(void)
{
	struct timespec t;
	clock_gettime(CLOCK_MONOTONIC, &t);
	return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int main(int argc, char **argv)
{
	long n = argc > 1 ? strtol(argv[1], NULL, 10) : 80000;
	if (n < 1 || n > 10000000) {
		fprintf(stderr, "usage: bench_dbc [N], 1..10000000\n");
		return 2;
	}
	size_t cap = (size_t)n * 200 + 1024, len = 0;
	char *t = malloc(cap);
	if (!t)
		return 1;
	len += (size_t)snprintf(t + len, cap - len, "VERSION \"\"\nBU_: A B\n");
	for (long i = 0; i < n; i++) {
		unsigned long id = i < 2048 ? (unsigned long)i : 0x80000000ul | (unsigned long)i;
		len += (size_t)snprintf(t + len, cap - len,
					"BO_ %lu M%ld: 8 A\n SG_ S%lda : 0|16@1+ (1,0) [0|65535] \"\" B\n"
					" SG_ S%ldb : 16|16@1+ (0.1,0) [0|6553.5] \"V\" B\n", id, i, i, i);
	}
	len += (size_t)snprintf(t + len, cap - len, "BA_DEF_ BO_ \"GenMsgCycleTime\" INT 0 65535;\n");
	for (long i = 0; i < n; i += 7) {
		unsigned long id = i < 2048 ? (unsigned long)i : 0x80000000ul | (unsigned long)i;
		len += (size_t)snprintf(t + len, cap - len, "BA_ \"GenMsgCycleTime\" BO_ %lu 10;\n"
					"CM_ BO_ %lu \"message %ld\";\n", id, id, i);
	}
	can_dbc *dbc;
	can_diag d;
	double t0 = now_s();
	int rc = can_dbc_parse(t, len, "bench.dbc", &dbc, &d);
	double t1 = now_s();
	if (rc) {
		can_diag_print(&d, stderr);
		return 1;
	}
	printf("bench_dbc: %ld messages, %.1f MB: parsed and checked in %.3f s\n", n, (double)len / 1e6,
	       t1 - t0);
	can_dbc_free(dbc);
	free(t);
	return 0;
}
