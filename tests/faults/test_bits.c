/* SPDX-License-Identifier: GPL-3.0-or-later */
/* test_bits.c - the bit time of a CAN frame (bus.bitrate): the unstuffed
 * lengths of the standard (47 + 8 n bits, 11-bit id) and extended (67 + 8 n)
 * frames, the stuff bits of the all-zero frame counted by hand, and the
 * worst-case bound on stuffing, floor((g - 1) / 4) for the g bits from SOF to
 * the CRC, on 100000 seeded random frames. */
#include "faults.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int fails;
#define CHECK(c, ...) do { if (!(c)) { printf("FAIL %s:%d: ", __FILE__, __LINE__); printf(__VA_ARGS__); printf("\n"); fails++; } } while (0)

int main(void)
{
	can_msg m;
	for (unsigned n = 0; n <= 8; n++) {
		memset(&m, 0, sizeof m);
		m.id = 0x555, m.len = (uint8_t)n;
		CHECK(hf_frame_bits(&m, 0) == 47 + 8 * n, "standard, %u bytes: %u bits", n, hf_frame_bits(&m, 0));
		m.flags = CAN_MSG_EFF, m.id = 0x1555555;
		CHECK(hf_frame_bits(&m, 0) == 67 + 8 * n, "extended, %u bytes: %u bits", n, hf_frame_bits(&m, 0));
	}
	/* id 0, no data: SOF, 11 id bits, RTR, IDE, r0, DLC and a CRC of 0: 34
	 * dominant bits, a stuff bit after each five: 6 */
	memset(&m, 0, sizeof m);
	CHECK(hf_frame_bits(&m, 1) == 47 + 6, "the all-zero frame: %u bits, want 53", hf_frame_bits(&m, 1));
	unsigned seed = 7, worst = 0, best = 1000;
	for (int i = 0; i < 100000; i++) {
		memset(&m, 0, sizeof m);
		seed = seed * 1103515245u + 12345u;
		int ext = (seed >> 16) & 1;
		m.flags = ext ? CAN_MSG_EFF : 0;
		seed = seed * 1103515245u + 12345u;
		m.id = ext ? (seed >> 3) & 0x1FFFFFFF : (seed >> 8) & 0x7FF;
		seed = seed * 1103515245u + 12345u;
		m.len = (uint8_t)((seed >> 16) % 9);
		for (unsigned j = 0; j < m.len; j++) {
			seed = seed * 1103515245u + 12345u;
			m.data[j] = (uint8_t)(seed >> 16);
		}
		unsigned raw = hf_frame_bits(&m, 0), st = hf_frame_bits(&m, 1);
		unsigned g = (ext ? 54 : 34) + 8u * m.len;
		CHECK(st >= raw && st - raw <= (g - 1) / 4, "frame %d: %u bits stuffed, %u raw, bound %u", i, st,
		      raw, (g - 1) / 4);
		if (st - raw > worst)
			worst = st - raw;
		if (st - raw < best)
			best = st - raw;
	}
	printf("frame bits: standard 47 + 8n, extended 67 + 8n, the all-zero frame 53; 100000 random frames "
	       "stuffed with %u to %u bits, all within floor((g - 1) / 4)\n", best, worst);
	printf("test_bits: %d failure(s)\n", fails);
	return fails != 0;
}
