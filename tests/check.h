/* SPDX-License-Identifier: GPL-3.0-or-later */
/* check.h - the tiny assertion helpers the C tests share. */
#ifndef HIL_TESTS_CHECK_H
#define HIL_TESTS_CHECK_H

#include <math.h>
#include <stdio.h>

static int g_fails, g_checks;

#define CHECK(cond, ...)                                                        \
	do {                                                                    \
		g_checks++;                                                     \
		if (!(cond)) {                                                  \
			g_fails++;                                              \
			printf("FAIL %s:%d: %s: ", __FILE__, __LINE__, #cond);  \
			printf(__VA_ARGS__);                                    \
			printf("\n");                                           \
		}                                                               \
	} while (0)

#define CHECK_NEAR(a, b, tol, what)                                              \
	CHECK(fabs((double)(a) - (double)(b)) <= (tol), "%s: %.9g, want %.9g +- %g", \
	      what, (double)(a), (double)(b), (double)(tol))

static int check_done(const char *name)
{
	printf("%s: %d checks, %d failed\n", name, g_checks, g_fails);
	return g_fails ? 1 : 0;
}

#endif
