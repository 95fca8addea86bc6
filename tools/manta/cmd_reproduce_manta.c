/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * cmd_reproduce_manta.c - `hil reproduce manta`: the manta paper's experiments
 * in simulated time, model beside paper, with plots and a machine-readable
 * list of checks.
 */
#include "hil_cmd.h"
#include "manta_repro.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char help[] =
	"usage: hil reproduce manta [--out DIR] [--json] [--quick] [--strips N]\n"
	"       hil reproduce manta --fit | --convergence\n"
	"\n"
	"Runs the experiments of the robotic-manta paper (Zhang et al., IEEE T-SMC:\n"
	"Systems 52(3), 2022) on the manta plant in simulated time, each from rest,\n"
	"with the reference PID crank controller closing the loop through the\n"
	"plant's encoders, and prints every reported result beside the model's:\n"
	"\n"
	"  linear swimming   1.0 Hz, beta 45 deg: mean speed over the last three\n"
	"                    cycles (paper 0.37 m/s) and maximum (0.42 m/s); speed\n"
	"                    against f and beta (Fig. 11); fluctuation (Fig. 10)\n"
	"  pivot turn        beta_l = -beta_r = 60 deg, 1.0 Hz (paper 68.9 deg/s)\n"
	"  pitch             psi_b 280 -> 80 deg (Fig. 12); stable pitch against\n"
	"                    psi_b and f (Fig. 15, 30 s per case); 260/80/260 deg\n"
	"                    at 1.0 Hz (Fig. 16, phase III: peak nose-down pitch\n"
	"                    rate 72.3 deg/s; minimum radius 205 mm of the path\n"
	"                    averaged over one flapping period)\n"
	"\n"
	"options:\n"
	"  --out DIR      write fig10.svg, fig11.svg, fig12.svg, fig15.svg, fig16.svg\n"
	"                 into DIR (created if missing)\n"
	"  --json         print {\"checks\": [{name, paper, model, unit, tolerance,\n"
	"                 pass}, ...]} instead of the table\n"
	"  --quick        coarser grids for Figs. 11 and 15 (about 4x faster)\n"
	"  --strips N     film strips per fin (default from the convergence study)\n"
	"  --fit          re-run the calibration (Nelder-Mead on the film\n"
	"                 coefficients, then C_M,z) from the defaults and print it\n"
	"  --convergence  steady speed and fin force against the strip count\n"
	"\n"
	"Tolerances: 10 % on speeds, 15 % on the yaw rate, 20 % on the Fig. 16\n"
	"figures; qualitative results are 1 (holds) or 0, tolerance 0.\n"
	"Exit status: 0 when run (whatever the checks say), 1 on a runtime failure\n"
	"(a plot could not be written), 2 on bad arguments.\n"
	"\n"
	"examples:  hil reproduce manta --out figs\n"
	"           hil reproduce manta --json --quick\n";

static int parse(int argc, char **argv, repro_opts *o)
{
	memset(o, 0, sizeof *o);
	for (int i = 1; i < argc; i++) {
		const char *a = argv[i];
		if (!strcmp(a, "--json"))
			o->json = 1;
		else if (!strcmp(a, "--quick"))
			o->quick = 1;
		else if (!strcmp(a, "--fit"))
			o->fit = 1;
		else if (!strcmp(a, "--convergence"))
			o->convergence = 1;
		else if (!strcmp(a, "--out") && i + 1 < argc)
			o->out_dir = argv[++i];
		else if (!strcmp(a, "--strips") && i + 1 < argc) {
			char *end;
			long n = strtol(argv[++i], &end, 10);
			if (*end || n < 1 || n > 64) {
				fprintf(stderr, "%s: --strips: '%s' is not a count in 1..64\n", argv[0], argv[i]);
				return -EINVAL;
			}
			o->strips = (int)n;
		} else {
			fprintf(stderr, "%s: unknown or incomplete argument '%s' (see --help)\n", argv[0], a);
			return -EINVAL;
		}
	}
	return 0;
}

int cmd_reproduce_manta(int argc, char **argv)
{
	repro_opts o;
	for (int i = 1; i < argc; i++)
		if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
			fputs(help, stdout);
			return HIL_EXIT_OK;
		}
	if (parse(argc, argv, &o))
		return HIL_EXIT_BADINPUT;
	if (o.out_dir && mkdir(o.out_dir, 0777) && errno != EEXIST) {
		fprintf(stderr, "%s: mkdir %s: %s\n", argv[0], o.out_dir, strerror(errno));
		return HIL_EXIT_RUNTIME;
	}
	if (o.fit)
		return repro_fit(&o) ? HIL_EXIT_RUNTIME : HIL_EXIT_OK;
	if (o.convergence)
		return repro_convergence(&o) ? HIL_EXIT_RUNTIME : HIL_EXIT_OK;
	return repro_all(&o) ? HIL_EXIT_RUNTIME : HIL_EXIT_OK;
}
