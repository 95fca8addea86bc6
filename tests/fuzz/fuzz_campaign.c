/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * fuzz_campaign.c - libFuzzer on hil campaign's readers: the first byte
 * chooses; 0-127: the rest is a campaign file (beside a fixed base scenario);
 * 128-255: the rest, split at the first two NUL bytes, is a campaign
 * directory's campaign.json, runs/0/result.json and runs/0/verdict.json, as
 * another engine (or a hand) may have left them, collected.
 */
#include "campaign.h"

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* hil.c's, which the harness does not link (its main) */
int hil_cmd_num(const char *s, double lo, double hi, double *v)
{
	char *end;
	double x = strtod(s, &end);
	if (end == s || *end || !(x >= lo && x <= hi))
		return -1;
	*v = x;
	return 0;
}

static char dir[64];

static void cleanup(void)
{
	char cmd[96];
	snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
	if (dir[0] && system(cmd) != 0)
		fprintf(stderr, "fuzz_campaign: could not remove %s\n", dir);
}

static void put(const char *name, const uint8_t *d, size_t n)
{
	char p[160];
	snprintf(p, sizeof p, "%s/%s", dir, name);
	FILE *f = fopen(p, "wb");
	if (f) {
		fwrite(d, 1, n, f);
		fclose(f);
	}
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	if (!dir[0]) {
		snprintf(dir, sizeof dir, "/tmp/fuzz-campaign-%d", (int)getpid());
		mkdir(dir, 0755);
		atexit(cleanup);
		char p[128];
		snprintf(p, sizeof p, "%s/runs", dir);
		mkdir(p, 0755);
		snprintf(p, sizeof p, "%s/runs/0", dir);
		mkdir(p, 0755);
		static const char base[] = "scenario:\n  config: nowhere.yaml\n  duration_s: 2\nfaults:\n"
					   "  - {name: f, kind: bus.drop, message: Encoder_L1, at_s: 1}\n"
					   "expect:\n  - eventually: t > 1\n";
		put("base.yaml", (const uint8_t *)base, sizeof base - 1);
	}
	if (!size)
		return 0;
	if (data[0] < 128) {
		put("c.yaml", data + 1, size - 1);
		char p[128];
		snprintf(p, sizeof p, "%s/c.yaml", dir);
		hil_campaign_read(p);
		return 0;
	}
	const uint8_t *a = data + 1, *end = data + size;
	const uint8_t *z1 = memchr(a, 0, (size_t)(end - a));
	const uint8_t *b = z1 ? z1 + 1 : end;
	const uint8_t *z2 = b < end ? memchr(b, 0, (size_t)(end - b)) : NULL;
	const uint8_t *c = z2 ? z2 + 1 : end;
	put("campaign.json", a, (size_t)((z1 ? z1 : end) - a));
	put("runs/0/result.json", b, (size_t)((z2 ? z2 : end) - b));
	put("runs/0/verdict.json", c, (size_t)(end - c));
	hil_campaign_collect(dir, 1);
	return 0;
}
