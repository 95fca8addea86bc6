/* SPDX-License-Identifier: GPL-3.0-or-later */
/* hil.c - the front door: git-style dispatch to the subcommands of commands.h. */
#include "hil_cmd.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct hil_cmd {
	const char *name;
	hil_cmd_fn fn;
	const char *summary;
} hil_cmd;

static const hil_cmd cmds[] = {
#define HIL_CMD(name, fn, summary) {name, fn, summary},
#include "commands.h"
#undef HIL_CMD
};
#define N_CMDS (sizeof cmds / sizeof cmds[0])

static void usage(FILE *f)
{
	fprintf(f,
		"usage: hil COMMAND [SUBCOMMAND] [ARGS...]\n"
		"\n"
		"A real-time hardware-in-the-loop bridge for bio-inspired underwater\n"
		"robots: plant models of a robotic manta and momentum-wheel fish, CAN\n"
		"(SocketCAN, DBC catalogs, candump logs) and DDS monitoring.\n"
		"\n"
		"commands:\n");
	for (size_t i = 0; i < N_CMDS; i++)
		fprintf(f, "  %-18s %s\n", cmds[i].name, cmds[i].summary);
	fprintf(f,
		"\n"
		"`hil COMMAND --help` explains one command, e.g. `hil dbc encode --help`.\n"
		"Exit status: 0 success, 1 runtime failure, 2 bad input.\n");
}

/* Does the command name equal argv[1] (one word) or "argv[1] argv[2]"? */
static int match(const char *name, int argc, char **argv, int *words)
{
	const char *sp = strchr(name, ' ');
	if (!sp) {
		*words = 1;
		return strcmp(name, argv[1]) == 0;
	}
	*words = 2;
	size_t n = (size_t)(sp - name);
	return argc > 2 && strlen(argv[1]) == n && strncmp(name, argv[1], n) == 0 &&
	       strcmp(sp + 1, argv[2]) == 0;
}

/* List the subcommands of a group ("hil dbc") when only the group is given. */
static int group_help(const char *group, FILE *f)
{
	size_t n = strlen(group);
	int found = 0;
	for (size_t i = 0; i < N_CMDS; i++) {
		if (strncmp(cmds[i].name, group, n) == 0 && cmds[i].name[n] == ' ') {
			if (!found)
				fprintf(f, "usage: hil %s SUBCOMMAND [ARGS...]\n\nsubcommands:\n", group);
			fprintf(f, "  %-18s %s\n", cmds[i].name, cmds[i].summary);
			found = 1;
		}
	}
	if (found)
		fprintf(f, "\n`hil %s SUBCOMMAND --help` explains one.\n", group);
	return found;
}

int main(int argc, char **argv)
{
	if (argc < 2) {
		usage(stderr);
		return HIL_EXIT_BADINPUT;
	}
	if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help")) {
		usage(stdout);
		return HIL_EXIT_OK;
	}
	if (!strcmp(argv[1], "--version")) {
		printf("hil %s\n", HIL_VERSION);
		return HIL_EXIT_OK;
	}
	for (size_t i = 0; i < N_CMDS; i++) {
		int words;
		if (!match(cmds[i].name, argc, argv, &words))
			continue;
		char full[64];
		snprintf(full, sizeof full, "hil %s", cmds[i].name);
		argv[words] = full;
		return cmds[i].fn(argc - words, argv + words);
	}
	int is_help = argc == 3 && (!strcmp(argv[2], "--help") || !strcmp(argv[2], "-h"));
	if (group_help(argv[1], is_help ? stdout : stderr)) {
		if (!is_help && argc > 2)
			fprintf(stderr, "hil %s: '%s' is not a subcommand\n", argv[1], argv[2]);
		return is_help ? HIL_EXIT_OK : HIL_EXIT_BADINPUT;
	}
	fprintf(stderr, "hil: '%s' is not a command; `hil --help` lists them\n", argv[1]);
	return HIL_EXIT_BADINPUT;
}

int hil_cmd_num(const char *s, double lo, double hi, double *v)
{
	char *end;
	errno = 0;
	*v = strtod(s, &end);
	return *s && !*end && errno == 0 && isfinite(*v) && *v >= lo && *v <= hi ? 0 : -1;
}
