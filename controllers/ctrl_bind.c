/* SPDX-License-Identifier: GPL-3.0-or-later */
/* ctrl_bind.c - DBC messages and signals found by name: no id or scaling in C. */
#include "ctrl.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

/* Index of prefix+field in m, or -1. */
static int sig_index(const can_msgdef *m, const char *prefix, const char *field)
{
	char name[128];
	snprintf(name, sizeof name, "%s%s", prefix, field);
	return can_msgdef_sig_index(m, name);
}

int ctrl_msg_sig(const ctrl_msg *b, const char *prefix, const char *field)
{
	return b->m ? sig_index(b->m, prefix, field) : -1;
}

int ctrl_msg_bind(ctrl_msg *b, const can_dbc *dbc, const char *msg, const char *prefix,
		  const char *const *fields, size_t n_fields, char *err, size_t errn)
{
	memset(b, 0, sizeof *b);
	b->last_tx_s = -INFINITY;
	b->rx_s = -INFINITY;
	b->m = can_dbc_find_name(dbc, msg);
	if (!b->m) {
		snprintf(err, errn, "message %s not in the catalog", msg);
		return -ENOENT;
	}
	if (b->m->n_sigs > CTRL_MAX_SIGS || n_fields > CTRL_MAX_FIELDS) {
		snprintf(err, errn, "message %s: too many signals", msg);
		return -E2BIG;
	}
	for (size_t i = 0; i < n_fields; i++) {
		b->idx[i] = sig_index(b->m, prefix, fields[i]);
		if (b->idx[i] < 0) {
			snprintf(err, errn, "message %s has no signal %s%s", msg, prefix, fields[i]);
			return -ENOENT;
		}
	}
	b->n_fields = n_fields;
	b->alive_idx = sig_index(b->m, prefix, "Alive");
	b->tick_idx = sig_index(b->m, prefix, "Tick");
	/* signals nobody sets are sent at their minimum (0 where allowed) */
	for (size_t i = 0; i < b->m->n_sigs; i++) {
		const can_sigdef *s = &b->m->sigs[i];
		b->phys[i] = can_sig_in_range(s, 0.0) ? 0.0 : s->min;
	}
	return 0;
}

int ctrl_msg_enum(const ctrl_msg *b, size_t field, const char *name, double *v, char *err,
		  size_t errn)
{
	const can_sigdef *s = &b->m->sigs[b->idx[field]];
	for (size_t i = 0; i < s->n_vals; i++)
		if (strcmp(s->vals[i].desc, name) == 0) {
			*v = (double)s->vals[i].value * s->factor + s->offset;
			return 0;
		}
	snprintf(err, errn, "signal %s of %s has no value '%s' in its value table", s->name,
		 b->m->name, name);
	return -ENOENT;
}

void ctrl_msg_range(const ctrl_msg *b, size_t field, double *lo, double *hi)
{
	const can_sigdef *s = &b->m->sigs[b->idx[field]];
	if (s->min == 0 && s->max == 0) {
		*lo = -INFINITY, *hi = INFINITY;
	} else {
		*lo = s->min, *hi = s->max;
	}
}
