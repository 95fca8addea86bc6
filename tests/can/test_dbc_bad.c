/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * test_dbc_bad.c - every file of the malformed-DBC corpus must be rejected
 * at the line and column its first line names, with a message that says
 * what was expected:   // expect: LINE:COL: words of the message
 */
#include "can.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int check(const char *path)
{
	char first[512];
	FILE *f = fopen(path, "r");
	if (!f || !fgets(first, sizeof first, f)) {
		printf("FAIL %s: cannot read\n", path);
		if (f)
			fclose(f);
		return 1;
	}
	fclose(f);
	int line, col, used = 0;
	if (sscanf(first, "// expect: %d:%d: %n", &line, &col, &used) != 2 || !used) {
		printf("FAIL %s: no '// expect: L:C: text' line\n", path);
		return 1;
	}
	char *want = first + used;
	want[strcspn(want, "\n")] = 0;
	can_dbc *dbc = NULL;
	can_diag d;
	int rc = can_dbc_load(path, &dbc, &d);
	if (rc == 0) {
		printf("FAIL %s: accepted\n", path);
		can_dbc_free(dbc);
		return 1;
	}
	if (d.line != line || d.col != col || !strstr(d.msg, want)) {
		printf("FAIL %s: want %d:%d '%s', got %d:%d '%s'\n", path, line, col, want, d.line, d.col,
		       d.msg);
		return 1;
	}
	printf("ok   %s:%d:%d: %s\n", strrchr(path, '/') ? strrchr(path, '/') + 1 : path, d.line, d.col,
	       d.msg);
	return 0;
}

int main(int argc, char **argv)
{
	int failed = 0;
	if (argc < 21) {
		printf("FAIL: the corpus must hold at least 20 files, got %d\n", argc - 1);
		return 1;
	}
	for (int i = 1; i < argc; i++)
		failed += check(argv[i]);
	printf("%d of %d malformed files rejected at the right place\n", argc - 1 - failed, argc - 1);
	return failed ? 1 : 0;
}
