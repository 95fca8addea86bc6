/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * fuzz_config.c - the robot config loader (libyaml's tree, every field,
 * every binding against the catalog and the plant) on any file.  The input
 * is written to a private directory beside copies of the robots' catalogs
 * (manta.dbc, fish.dbc), so that "dbc: manta.dbc" resolves.
 *
 * FUZZ_SOURCE_ROOT names the project (for the catalogs in configs/).
 */
#include "hil.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerInitialize(int *argc, char ***argv);

static char dir[256], path[300];

static void copy(const char *from, const char *to)
{
	FILE *a = fopen(from, "rb"), *b = fopen(to, "wb");
	char buf[8192];
	size_t n;
	while (a && b && (n = fread(buf, 1, sizeof buf, a)) > 0)
		fwrite(buf, 1, n, b);
	if (a)
		fclose(a);
	if (b)
		fclose(b);
}

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
	(void)argc, (void)argv;
	const char *root = getenv("FUZZ_SOURCE_ROOT");
	snprintf(dir, sizeof dir, "/tmp/fuzz-config-%d", (int)getpid());
	mkdir(dir, 0700);
	char from[600], to[600];
	static const char *const cat[] = {"manta.dbc", "fish.dbc"};
	for (int i = 0; i < 2; i++) {
		snprintf(from, sizeof from, "%s/configs/%s", root ? root : ".", cat[i]);
		snprintf(to, sizeof to, "%s/%s", dir, cat[i]);
		copy(from, to);
	}
	snprintf(path, sizeof path, "%s/robot.yaml", dir);
	return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	FILE *f = fopen(path, "wb");
	if (!f)
		return 0;
	fwrite(data, 1, size, f);
	fclose(f);
	static hil_config c;
	hil_cdiag d;
	if (hil_config_load(path, &c, &d) == 0)
		hil_config_free(&c);
	else if (d.line < 0 || d.col < 0 || !d.msg[0])
		abort(); /* a refusal says where and why */
	return 0;
}
