/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * codec.c - signal packing: raw fields in Intel and Motorola byte order,
 * raw <-> physical (sign, IEEE floats, factor, offset), and whole messages
 * with simple multiplexing.  The range policy is the caller's choice and is
 * never silent: clamping is counted, rejection names the signal.
 */
#include "can.h"

#include <errno.h>
#include <math.h>
#include <string.h>

int can_len_valid(unsigned len, int fd)
{
	if (len <= 8)
		return 1;
	if (!fd)
		return 0;
	return len == 12 || len == 16 || len == 20 || len == 24 || len == 32 || len == 48 ||
	       len == 64;
}

static uint64_t mask_bits(unsigned n)
{
	return n >= 64 ? ~0ULL : ((1ULL << n) - 1);
}

/* Intel: the field starts at its LSB and runs up through the bytes. */
static int get_intel(const can_sigdef *s, const uint8_t *data, size_t len, uint64_t *raw)
{
	uint64_t r = 0;
	unsigned got = 0, pos = s->start;
	while (got < s->len) {
		unsigned b = pos / 8, off = pos % 8;
		unsigned take = 8 - off < s->len - got ? 8 - off : s->len - got;
		if (b >= len)
			return -EINVAL;
		r |= (uint64_t)((data[b] >> off) & mask_bits(take)) << got;
		got += take;
		pos += take;
	}
	*raw = r;
	return 0;
}

/* Motorola: the field starts at its MSB (bit `start`) and runs down through
 * each byte, then on to bit 7 of the next byte. */
static int get_motorola(const can_sigdef *s, const uint8_t *data, size_t len, uint64_t *raw)
{
	uint64_t r = 0;
	unsigned rem = s->len, pos = s->start;
	while (rem) {
		unsigned b = pos / 8, off = pos % 8;
		unsigned take = off + 1 < rem ? off + 1 : rem;
		if (b >= len)
			return -EINVAL;
		unsigned lo = off + 1 - take;
		r = (r << take) | ((data[b] >> lo) & mask_bits(take)); /* take <= 8 */
		rem -= take;
		pos = (b + 1) * 8 + 7;
	}
	*raw = r;
	return 0;
}

int can_sig_get_raw(const can_sigdef *s, const uint8_t *data, size_t len, uint64_t *raw)
{
	return s->big_endian ? get_motorola(s, data, len, raw) : get_intel(s, data, len, raw);
}

static void put_bits(uint8_t *byte, unsigned lo, unsigned n, uint64_t bits)
{
	uint8_t m = (uint8_t)(mask_bits(n) << lo);
	*byte = (uint8_t)((*byte & ~m) | ((bits << lo) & m));
}

void can_sig_put_raw(const can_sigdef *s, uint8_t *data, uint64_t raw)
{
	raw &= mask_bits(s->len);
	if (!s->big_endian) {
		unsigned put = 0, pos = s->start;
		while (put < s->len) {
			unsigned off = pos % 8;
			unsigned take = 8 - off < s->len - put ? 8 - off : s->len - put;
			put_bits(&data[pos / 8], off, take, raw >> put);
			put += take;
			pos += take;
		}
		return;
	}
	unsigned rem = s->len, pos = s->start;
	while (rem) {
		unsigned b = pos / 8, off = pos % 8;
		unsigned take = off + 1 < rem ? off + 1 : rem;
		put_bits(&data[b], off + 1 - take, take, raw >> (rem - take));
		rem -= take;
		pos = (b + 1) * 8 + 7;
	}
}

double can_sig_raw_to_phys(const can_sigdef *s, uint64_t raw)
{
	double v;
	if (s->valtype == CAN_VAL_FLOAT32) {
		uint32_t u = (uint32_t)raw;
		float fv;
		memcpy(&fv, &u, sizeof fv);
		v = fv;
	} else if (s->valtype == CAN_VAL_FLOAT64) {
		memcpy(&v, &raw, sizeof v);
	} else if (s->is_signed) {
		int64_t x = (int64_t)raw;
		if (s->len < 64 && (raw >> (s->len - 1)) & 1)
			x = (int64_t)(raw | ~mask_bits(s->len));
		v = (double)x;
	} else {
		v = (double)raw;
	}
	return v * s->factor + s->offset;
}

static int has_range(const can_sigdef *s)
{
	return !(s->min == 0.0 && s->max == 0.0);
}

int can_sig_in_range(const can_sigdef *s, double phys)
{
	if (!has_range(s))
		return 1;
	double eps = fabs(s->factor) * 1e-6;
	return phys >= s->min - eps && phys <= s->max + eps;
}

/* The raw integer limits of s's field, as doubles. */
/* The raw field's range, exactly: [lo, lim) as doubles (lim a power of two,
 * so exact), and its top as an integer.  A field of more than 53 bits has
 * a top that no double holds: 2^63 - 1 rounds to 2^63 = lim, so a value
 * that rounds to lim there is the top itself, not past it. */
static void raw_limits(const can_sigdef *s, double *lo, double *lim, uint64_t *top)
{
	unsigned n = s->len ? s->len : 1;
	if (s->is_signed) {
		*lo = -ldexp(1.0, (int)n - 1);
		*lim = ldexp(1.0, (int)n - 1);
		*top = (1ULL << (n - 1)) - 1;
	} else {
		*lo = 0.0;
		*lim = ldexp(1.0, (int)n);
		*top = n >= 64 ? ~0ULL : (1ULL << n) - 1;
	}
}

static int float_to_raw(const can_sigdef *s, double x, uint64_t *raw)
{
	if (s->valtype == CAN_VAL_FLOAT32) {
		float fv = (float)x;
		uint32_t u;
		memcpy(&u, &fv, sizeof u);
		*raw = u;
		return isfinite(fv) ? 0 : -ERANGE;
	}
	memcpy(raw, &x, sizeof *raw);
	return 0;
}

int can_sig_phys_to_raw(const can_sigdef *s, double phys, can_range_policy pol, uint64_t *raw)
{
	int clamped = 0;
	if (!isfinite(phys))
		return -EDOM;
	if (!can_sig_in_range(s, phys)) {
		if (pol == CAN_RANGE_REJECT)
			return -ERANGE;
		phys = phys < s->min ? s->min : s->max;
		clamped = 1;
	}
	double x = (phys - s->offset) / s->factor;
	if (s->valtype != CAN_VAL_INT) {
		int rc = float_to_raw(s, x, raw);
		return rc ? rc : clamped;
	}
	double lo, lim;
	uint64_t top;
	raw_limits(s, &lo, &lim, &top);
	x = nearbyint(x);
	int at_top = x == lim && s->len > 53; /* the top, rounded up to lim */
	if (x < lo || (x >= lim && !at_top)) {
		if (pol == CAN_RANGE_REJECT)
			return -ERANGE;
		clamped = 1;
	}
	if (x >= lim)
		*raw = top;             /* (as an integer: 2^63 - 1 has no double) */
	else if (x < lo)
		*raw = s->is_signed ? (uint64_t)(-(int64_t)top - 1) & mask_bits(s->len) : 0;
	else if (s->is_signed)
		*raw = (uint64_t)(int64_t)x & mask_bits(s->len);
	else
		*raw = (uint64_t)x;
	return clamped;
}

int can_sig_active(const can_msgdef *m, const can_sigdef *s, uint64_t muxval)
{
	(void)m;
	return s->mux != CAN_MUX_MUXED || s->mux_val == muxval;
}

int can_msg_decode(const can_msgdef *m, const can_msg *f, double *phys, uint8_t *active)
{
	uint64_t muxval = 0, raw;
	int out_of_range = 0;
	if (f->len < m->dlc)
		return -EINVAL;
	if (m->mux_index >= 0 &&
	    can_sig_get_raw(&m->sigs[m->mux_index], f->data, f->len, &muxval))
		return -EINVAL;
	for (size_t i = 0; i < m->n_sigs; i++) {
		const can_sigdef *s = &m->sigs[i];
		active[i] = (uint8_t)can_sig_active(m, s, muxval);
		phys[i] = NAN;
		if (!active[i])
			continue;
		if (can_sig_get_raw(s, f->data, f->len, &raw))
			return -EINVAL;
		phys[i] = can_sig_raw_to_phys(s, raw);
		out_of_range += !can_sig_in_range(s, phys[i]);
	}
	return out_of_range;
}

int can_msg_encode(const can_msgdef *m, const double *phys, can_range_policy pol, can_msg *f,
		   int *bad_sig)
{
	uint64_t muxval = 0, raw;
	int clamped = 0;
	memset(f, 0, sizeof *f);
	f->id = m->id;
	f->flags = (uint8_t)((m->ext ? CAN_MSG_EFF : 0) | (m->dlc > 8 ? CAN_MSG_FD : 0));
	f->len = (uint8_t)m->dlc;
	if (m->mux_index >= 0) {
		int rc = can_sig_phys_to_raw(&m->sigs[m->mux_index], phys[m->mux_index], pol, &muxval);
		if (rc < 0) {
			if (bad_sig)
				*bad_sig = m->mux_index;
			return rc;
		}
	}
	for (size_t i = 0; i < m->n_sigs; i++) {
		const can_sigdef *s = &m->sigs[i];
		if (!can_sig_active(m, s, muxval))
			continue;
		int rc = can_sig_phys_to_raw(s, phys[i], pol, &raw);
		if (rc < 0) {
			if (bad_sig)
				*bad_sig = (int)i;
			return rc;
		}
		clamped += rc;
		can_sig_put_raw(s, f->data, raw);
	}
	return clamped;
}
