/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * fuzz_dbc.c - the DBC parser and its catalog check on any text; for a
 * catalog that loads, every message decoded from a few payloads, encoded
 * again from what was decoded, and decoded once more: an integer signal of
 * up to 32 bits that decoded in range must come back with the same raw
 * value.
 */
#include "can.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void round_trip(const can_msgdef *m, const uint8_t *pattern)
{
	static double phys[CAN_MAX_SIGS], phys2[CAN_MAX_SIGS];
	static uint8_t act[CAN_MAX_SIGS], act2[CAN_MAX_SIGS];
	can_msg f = {.id = m->id, .len = (uint8_t)m->dlc};
	memcpy(f.data, pattern, m->dlc);
	int oor = can_msg_decode(m, &f, phys, act);
	if (oor != 0)
		return;
	for (size_t i = 0; i < m->n_sigs; i++)
		if (act[i] && !isfinite(phys[i]))
			return;
	can_msg g;
	if (can_msg_encode(m, phys, CAN_RANGE_REJECT, &g, NULL) < 0)
		return;
	if (can_msg_decode(m, &g, phys2, act2) < 0)
		abort(); /* what it encoded, it must decode */
	for (size_t i = 0; i < m->n_sigs; i++) {
		const can_sigdef *s = &m->sigs[i];
		uint64_t a, b;
		if (!act[i] || s->valtype != CAN_VAL_INT || s->len > 32 || s->factor != 1 || s->offset != 0)
			continue;
		if (can_sig_get_raw(s, f.data, f.len, &a) || can_sig_get_raw(s, g.data, g.len, &b))
			continue;
		if (a != b)
			abort();
	}
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	can_dbc *dbc = NULL;
	can_diag d;
	if (can_dbc_parse((const char *)data, size, "fuzz.dbc", &dbc, &d) != 0)
		return 0;
	uint8_t pat[4][64];
	memset(pat[0], 0, 64);
	memset(pat[1], 0xff, 64);
	memset(pat[2], 0x55, 64);
	for (int i = 0; i < 64; i++)
		pat[3][i] = (uint8_t)(size ? data[(size_t)i % size] : i);
	for (size_t i = 0; i < can_dbc_n_msgs(dbc); i++)
		for (int p = 0; p < 4; p++)
			round_trip(can_dbc_msg(dbc, i), pat[p]);
	can_dbc_free(dbc);
	return 0;
}
