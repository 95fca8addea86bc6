/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * fuzz_scenario.c - the fault scenario reader and binder (YAML tree, faults,
 * triggers, predicates against the manta's ports and catalog) on any file,
 * then the engine's hooks for a few hundred ticks on what it accepted: frames
 * both ways, inputs, outputs, the queue of held frames and the verdict.
 *
 * FUZZ_SOURCE_ROOT names the project (configs/manta.yaml).
 */
#include "faults.h"
#include "hil.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerInitialize(int *argc, char ***argv);

static char path[300];
static hil_config cfg;
static hf_scenario sc;

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
	(void)argc, (void)argv;
	const char *root = getenv("FUZZ_SOURCE_ROOT");
	char p[600];
	snprintf(p, sizeof p, "%s/configs/manta.yaml", root ? root : ".");
	hil_cdiag d;
	if (hil_config_load(p, &cfg, &d)) {
		fprintf(stderr, "fuzz_scenario: %s: %s\n", p, d.msg);
		exit(1);
	}
	char dir[256];
	snprintf(dir, sizeof dir, "/tmp/fuzz-scenario-%d", (int)getpid());
	mkdir(dir, 0700);
	snprintf(path, sizeof path, "%s/s.yaml", dir);
	return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	FILE *f = fopen(path, "wb");
	if (!f)
		return 0;
	fwrite(data, 1, size, f);
	fclose(f);
	hf_diag d;
	if (hf_scenario_read(path, &sc, &d) == 0 && hf_scenario_bind(&sc, &cfg, &d) == 0) {
		hil_faults h;
		hf_hooks(&sc, &h);
		double y[HIL_MAX_PORTS], u[HIL_MAX_PORTS];
		can_msg extra[64];
		size_t n_out = cfg.ops->n_out, n_in = cfg.ops->n_in;
		int64_t ticks = sc.duration_s * cfg.rate_hz < 300 ? (int64_t)(sc.duration_s * cfg.rate_hz) : 300;
		for (int64_t k = 0; k <= ticks; k++) {
			for (size_t i = 0; i < n_out; i++)
				y[i] = (k % 7 == 3 && i == 5) ? NAN : sin(0.01 * (double)(k + (int64_t)i));
			h.outputs(h.ctx, k, y, n_out);
			can_msg m = {.id = (uint32_t)(0x100 + (k % 0x80)), .len = (uint8_t)(k % 9)};
			memset(m.data, (int)k, sizeof m.data);
			h.tx_frame(h.ctx, k, &m);
			m.id = (uint32_t)(0x010 + (k % 0x120));
			h.rx_frame(h.ctx, k, &m);
			h.tx_extra(h.ctx, k, extra, 64);
			h.rx_extra(h.ctx, k + 1, extra, 64);
			for (size_t i = 0; i < n_in; i++)
				u[i] = cos(0.02 * (double)k + (double)i);
			h.inputs(h.ctx, k + 1, u, n_in);
			int64_t et;
			int arg;
			while (h.next_event(h.ctx, &et, &arg))
				if (arg < 0 || (size_t)arg >= h.n_names || !h.names[arg])
					abort();
		}
		hil_stats st;
		memset(&st, 0, sizeof st);
		hf_finish(&sc, &st, 1, NULL);
		FILE *nul = fopen("/dev/null", "w");
		if (nul) {
			hf_report(&sc, nul);
			hf_json(&sc, &st, 1, nul);
			hf_junit_suite(&sc, 1, NULL, 0, nul);
			fclose(nul);
		}
	}
	hf_scenario_free(&sc);
	return 0;
}
