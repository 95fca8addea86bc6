/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * test_config_bad.c - every robot config of the malformed corpus is refused
 * at the line and column its first line names, with the field in the
 * message:   # expect: LINE:COL: words of the message
 * and the shipped configs load.
 */
#include "hil.h"

#include <stdio.h>
#include <string.h>

static int check_bad(const char *path)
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
	if (sscanf(first, "# expect: %d:%d: %n", &line, &col, &used) != 2 || !used) {
		printf("FAIL %s: no '# expect: L:C: text' line\n", path);
		return 1;
	}
	char *want = first + used;
	want[strcspn(want, "\n")] = 0;
	static hil_config c;
	hil_cdiag d;
	if (hil_config_load(path, &c, &d) == 0) {
		printf("FAIL %s: accepted\n", path);
		hil_config_free(&c);
		return 1;
	}
	if (d.line != line || d.col != col || !strstr(d.msg, want)) {
		printf("FAIL %s: want %d:%d '%s', got %d:%d '%s'\n", path, line, col, want, d.line, d.col,
		       d.msg);
		return 1;
	}
	printf("ok   %s:%d:%d: %s\n", strrchr(path, '/') + 1, d.line, d.col, d.msg);
	return 0;
}

static int check_good(const char *path)
{
	static hil_config c;
	hil_cdiag d;
	if (hil_config_load(path, &c, &d)) {
		printf("FAIL %s:%d:%d: %s\n", path, d.line, d.col, d.msg);
		return 1;
	}
	printf("ok   %s loads: %zu command and %zu feedback frames bound\n", path, c.n_rx, c.n_tx);
	hil_config_free(&c);
	return 0;
}

int main(int argc, char **argv)
{
	int failed = 0, n_bad = 0;
	for (int i = 1; i < argc; i++) {
		if (strstr(argv[i], "/bad/")) {
			failed += check_bad(argv[i]);
			n_bad++;
		} else {
			failed += check_good(argv[i]);
		}
	}
	if (n_bad < 20) {
		printf("FAIL: the corpus must hold at least 20 files, has %d\n", n_bad);
		failed++;
	}
	printf("%s (%d failures)\n", failed ? "FAILED" : "passed", failed);
	return failed ? 1 : 0;
}
