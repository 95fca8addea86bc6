/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * explain_visibility.c - how visible given parameters are in a record
 * (explain.h: hil_explain_visibility).  Takes a config, a record and
 * parameters (names, values); replays the base and the extended model on
 * the record's commands and gives the largest channel's RMS difference
 * between them in noise units, and that channel.
 */
#include "explain_internal.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

int hil_explain_visibility(const hil_config *c, const hil_data *d, const hil_explain_opts *oin, size_t n,
			   const char *const *names, const double *values, double *snr, char *chan,
			   size_t chann, char *err, size_t errn)
{
	hil_explain_opts o;
	if (oin)
		o = *oin;
	else
		hil_explain_opts_default(&o);
	hil_explain_result r;
	memset(&r, 0, sizeof r);
	*snr = 0;
	if (!c->ops->noise_sd || c->ops->n_out > 128 || n > MAX_SET) {
		snprintf(err, errn, "plant %s: no noise levels, or too many parameters", c->ops->name);
		return -EINVAL;
	}
	ctx x;
	ex_ctx_init(&x, c, &o);
	double *pred[2] = {NULL, NULL};
	int rc = ex_replay_setup(&x, d, &o, &r, err, errn);
	if (!rc)
		rc = ex_observe(&x, d, &o, &r, err, errn);
	if (!rc) {
		rc = -ENOMEM;
		pred[0] = malloc(x.n_obs * sizeof(double)), pred[1] = malloc(x.n_obs * sizeof(double));
	}
	if (pred[0] && pred[1]) {
		model m[2] = {{0}, {0}};
		for (size_t i = 0; i < n; i++)
			ex_model_set(&m[1], names[i], values[i]);
		ex_leave_out_impacts(&x, m, 2, &r, NULL);
		int rcs[2];
		ex_run_batch(&x, m, 2, pred, rcs);
		rc = rcs[0] || rcs[1] ? -EINVAL : 0;
		if (rc)
			snprintf(err, errn, "the plant failed on the recorded commands");
		double ss[128] = {0};
		size_t cnt[128] = {0};
		for (size_t i = 0; !rc && i < x.n_obs; i++) {
			double e = (pred[1][i] - pred[0][i]) * x.w[i];
			ss[x.chan[i]] += e * e, cnt[x.chan[i]]++;
		}
		for (size_t k = 0; !rc && k < r.n_ch; k++) {
			double v = cnt[k] ? sqrt(ss[k] / (double)cnt[k]) : 0;
			if (v > *snr) {
				*snr = v;
				if (chan)
					snprintf(chan, chann, "%s", r.ch[k].port);
			}
		}
	}
	free(pred[0]), free(pred[1]);
	ex_ctx_free(&x);
	free(r.ch);
	return rc;
}
