/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * fuzz_data.c - the measured-data readers: the input as a form (b) CSV and
 * as a form (a) can.log through the fish's catalog; a record that reads is
 * put on the bridge's ticks (its PlantSync frames, or the grid) and its
 * commands laid out tick by tick as a replay does, which must either hold
 * the span or refuse it, never overflow.
 *
 * FUZZ_SOURCE_ROOT names the project (for configs/fish.yaml).
 */
#include "hil.h"
#include "hil_data.h"
#include "hil_replay.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerInitialize(int *argc, char ***argv);

static char csv[300], log_[300];
static hil_config cfg;

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
	(void)argc, (void)argv;
	const char *root = getenv("FUZZ_SOURCE_ROOT");
	char p[600];
	snprintf(p, sizeof p, "%s/configs/fish.yaml", root ? root : ".");
	hil_cdiag d;
	if (hil_config_load(p, &cfg, &d)) {
		fprintf(stderr, "fuzz_data: %s:%d: %s\n", d.file, d.line, d.msg);
		exit(1);
	}
	snprintf(csv, sizeof csv, "/tmp/fuzz-data-%d.csv", (int)getpid());
	snprintf(log_, sizeof log_, "/tmp/fuzz-data-%d.log", (int)getpid());
	return 0;
}

static void replay(hil_data *d)
{
	double t0, *u = NULL;
	size_t n_ticks, n_found;
	char err[320];
	/* a span a replay holds is laid out for its first 2 s at most (the
	 * refusal of a longer one is checked before its first byte) */
	hil_replay_in_opts o = {.duration_s = 0};
	double lo = 1e300, hi = -1e300;
	for (size_t i = 0; i < d->n_ch; i++)
		if (d->ch[i].n) {
			lo = d->ch[i].t_s[0] < lo ? d->ch[i].t_s[0] : lo;
			hi = d->ch[i].t_s[d->ch[i].n - 1] > hi ? d->ch[i].t_s[d->ch[i].n - 1] : hi;
		}
	if (hi - lo > 2 && hi - lo < 1e7)
		o.duration_s = 2;
	if (hil_replay_inputs_with(&cfg, d, &o, &t0, &n_ticks, &u, &n_found, err, sizeof err) == 0)
		free(u);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	const char *paths[2] = {csv, log_};
	for (int form = 0; form < 2; form++) {
		FILE *f = fopen(paths[form], "wb");
		if (!f)
			return 0;
		fwrite(data, 1, size, f);
		fclose(f);
		hil_data d;
		hil_data_report r;
		hil_data_diag dg;
		hil_data_init(&d);
		hil_data_report_init(&r);
		int rc = form == 0 ? hil_data_read_csv(csv, NULL, &d, &r, &dg)
				   : hil_data_read_can(log_, cfg.dbc, NULL, NULL, &d, &r, &dg);
		if (rc == 0) {
			hil_sync_info sy;
			if (form == 1 && hil_replay_sync_ticks(&cfg, &d, &sy) == 0 && !sy.applied) {
				hil_snap_info si;
				hil_replay_snap_stamps(&cfg, &d, &si);
			}
			replay(&d);
		} else if (!dg.msg[0]) {
			abort(); /* a refusal says why */
		}
		hil_data_free(&d);
	}
	return 0;
}
