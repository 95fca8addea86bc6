/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * log.c - the candump -L / canplayer -I log format, both ways:
 *
 *   (1699999999.123456) vcan0 123#DEADBEEF       classic, 11-bit id (3 digits)
 *   (1699999999.123456) vcan0 1F334455#11        classic, 29-bit id (8 digits)
 *   (1699999999.123456) vcan0 123#R  / 123#R4    remote frame (with its DLC)
 *   (1699999999.123456) vcan0 123##311223344     FD: '##', a flags nibble
 *                                                 (1 BRS, 2 ESI, 4 FDF), then data
 *   (1699999999.123456) vcan0 20000004#000C...   error frame (CAN_ERR_FLAG set)
 *
 * so that logs move between this project and can-utils unchanged.
 */
#include "can.h"

#include <ctype.h>
#include <errno.h>
#include <stdarg.h>
#include <string.h>

#define ERR_FLAG 0x20000000u /* CAN_ERR_FLAG in the id of error frames */

static const char hexd[] = "0123456789ABCDEF";

int can_frame_format(const can_msg *f, char *buf, size_t n)
{
	char tmp[16 + 3 + 2 * CAN_MSG_MAXLEN + 4];
	size_t k = 0;
	int w;
	if (f->flags & CAN_MSG_ERR)
		w = snprintf(tmp, sizeof tmp, "%08X", (f->id & 0x1fffffffu) | ERR_FLAG);
	else if (f->flags & CAN_MSG_EFF)
		w = snprintf(tmp, sizeof tmp, "%08X", f->id & 0x1fffffffu);
	else
		w = snprintf(tmp, sizeof tmp, "%03X", f->id & 0x7ffu);
	k = (size_t)w;
	tmp[k++] = '#';
	if (f->flags & CAN_MSG_FD) {
		tmp[k++] = '#';
		tmp[k++] = hexd[((f->flags & CAN_MSG_BRS) ? 1 : 0) | ((f->flags & CAN_MSG_ESI) ? 2 : 0) |
				((f->flags & CAN_MSG_FDF) ? 4 : 0)];
	} else if (f->flags & CAN_MSG_RTR) {
		tmp[k++] = 'R';
		if (f->len > 0 && f->len <= 8)
			tmp[k++] = hexd[f->len];
		tmp[k] = 0;
		goto done;
	}
	for (unsigned i = 0; i < f->len && i < CAN_MSG_MAXLEN; i++) {
		tmp[k++] = hexd[f->data[i] >> 4];
		tmp[k++] = hexd[f->data[i] & 15];
	}
	tmp[k] = 0;
done:
	if (k + 1 > n)
		return -ENOSPC;
	memcpy(buf, tmp, k + 1);
	return (int)k;
}

int can_log_format(const can_msg *f, const char *iface, char *buf, size_t n)
{
	char frame[16 + 3 + 2 * CAN_MSG_MAXLEN + 4];
	int rc = can_frame_format(f, frame, sizeof frame);
	if (rc < 0)
		return rc;
	int64_t t = f->t_ns < 0 ? 0 : f->t_ns;
	int w = snprintf(buf, n, "(%lld.%06lld) %s %s", (long long)(t / 1000000000),
			 (long long)((t % 1000000000) / 1000), iface && *iface ? iface : "can0", frame);
	if (w < 0 || (size_t)w >= n)
		return -ENOSPC;
	return w;
}

static int bad(can_diag *d, int col, const char *fmt, ...)
{
	if (d) {
		d->col = col;
		va_list ap;
		va_start(ap, fmt);
		vsnprintf(d->msg, sizeof d->msg, fmt, ap);
		va_end(ap);
	}
	return -EINVAL;
}

static int nibble(char c)
{
	if (c >= '0' && c <= '9')
		return c - '0';
	c = (char)toupper((unsigned char)c);
	if (c >= 'A' && c <= 'F')
		return c - 'A' + 10;
	return -1;
}

/* Data bytes as hex pairs, with optional '.' separators, up to max bytes. */
static int parse_data(const char *s, size_t *i, can_msg *f, unsigned max, int col0, can_diag *d)
{
	unsigned len = 0;
	while (s[*i] && !isspace((unsigned char)s[*i]) && s[*i] != '_') {
		if (s[*i] == '.') {
			(*i)++;
			continue;
		}
		int hi = nibble(s[*i]), lo = hi < 0 ? -1 : nibble(s[*i + 1]);
		if (hi < 0 || lo < 0)
			return bad(d, col0 + (int)*i + (hi < 0 ? 0 : 1),
				   "expected hex data bytes (two digits each)");
		if (len >= max)
			return bad(d, col0 + (int)*i, "more than %u data bytes", max);
		f->data[len++] = (uint8_t)(hi << 4 | lo);
		*i += 2;
	}
	f->len = (uint8_t)len;
	return 0;
}

int can_frame_parse(const char *s, can_msg *f, can_diag *d)
{
	return can_log_parse(s, f, NULL, 0, d);
}

/* The largest whole second whose stamp in ns fits an int64_t (year 2262). */
#define STAMP_MAX_S 9223372035LL

/* "(sec.frac)" -> ns; returns characters consumed, -1 for no stamp, -2 for
 * one past STAMP_MAX_S. */
static int parse_stamp(const char *s, int64_t *t_ns)
{
	int64_t sec = 0, frac = 0;
	int i = 1, nd = 0, nf = 0;
	while (isdigit((unsigned char)s[i]) && nd < 12) {
		sec = sec * 10 + (s[i++] - '0');
		nd++;
	}
	if (nd == 0 || s[i] != '.')
		return -1;
	i++;
	while (isdigit((unsigned char)s[i])) {
		if (nf < 9) {
			frac = frac * 10 + (s[i] - '0');
			nf++;
		}
		i++;
	}
	if (nf == 0 || s[i] != ')')
		return -1;
	for (int k = nf; k < 9; k++)
		frac *= 10;
	if (sec > STAMP_MAX_S)
		return -2;
	*t_ns = sec * 1000000000 + frac;
	return i + 1;
}

/* "ID#..." starting at s[i]. */
static int parse_frame_at(const char *s, size_t i, can_msg *f, can_diag *d)
{
	size_t id0 = i;
	uint32_t id = 0;
	while (nibble(s[i]) >= 0 && i - id0 < 9)
		id = id << 4 | (uint32_t)nibble(s[i++]);
	size_t nd = i - id0;
	if (s[i] != '#')
		return bad(d, (int)i + 1, nd ? "expected '#' after the CAN id" :
				 "expected a CAN id in hex (3 digits standard, 8 extended)");
	if (nd != 3 && nd != 8)
		return bad(d, (int)id0 + 1, "a CAN id has 3 hex digits (standard) or 8 (extended), not %zu",
			   nd);
	if (nd == 3 && id > 0x7ff)
		return bad(d, (int)id0 + 1, "standard id %03X is above 7FF", id);
	if (nd == 8) {
		if (id & ERR_FLAG)
			f->flags |= CAN_MSG_ERR;
		else
			f->flags |= CAN_MSG_EFF;
		if (id & 0xc0000000u)
			return bad(d, (int)id0 + 1, "id %08X has flag bits set that a log cannot carry", id);
		id &= 0x1fffffffu;
	}
	f->id = id;
	i++;
	if (s[i] == '#') {
		int fl = nibble(s[i + 1]);
		if (fl < 0 || fl > 7)
			return bad(d, (int)i + 2, "expected an FD flags nibble (0..7) after '##'");
		f->flags |= (uint8_t)(CAN_MSG_FD | ((fl & 1) ? CAN_MSG_BRS : 0) |
				      ((fl & 2) ? CAN_MSG_ESI : 0) | ((fl & 4) ? CAN_MSG_FDF : 0));
		i += 2;
		int rc = parse_data(s, &i, f, 64, 1, d);
		if (rc)
			return rc;
		if (!can_len_valid(f->len, 1))
			return bad(d, (int)i + 1, "%u bytes is not a CAN FD length", f->len);
	} else if (s[i] == 'R' || s[i] == 'r') {
		f->flags |= CAN_MSG_RTR;
		i++;
		if (s[i] >= '0' && s[i] <= '8')
			f->len = (uint8_t)(s[i++] - '0');
	} else {
		int rc = parse_data(s, &i, f, 8, 1, d);
		if (rc)
			return rc;
		if (s[i] == '_' && nibble(s[i + 1]) >= 9)
			i += 2; /* a raw DLC code 9..F of an 8-byte frame: length stays 8 */
	}
	while (isspace((unsigned char)s[i]))
		i++;
	if (s[i])
		return bad(d, (int)i + 1, "unexpected text after the frame");
	return 0;
}

int can_log_parse(const char *line, can_msg *f, char *iface, size_t iface_n, can_diag *d)
{
	size_t i = 0;
	memset(f, 0, sizeof *f);
	f->t_ns = -1;
	if (iface && iface_n)
		iface[0] = 0;
	while (isspace((unsigned char)line[i]))
		i++;
	if (line[i] == '(') {
		int used = parse_stamp(line + i, &f->t_ns);
		if (used == -2)
			return bad(d, (int)i + 2, "time stamp past %lld s (the year 2262): not a clock's",
				   STAMP_MAX_S);
		if (used < 0)
			return bad(d, (int)i + 1, "expected a time stamp (seconds.fraction)");
		i += (size_t)used;
		while (isspace((unsigned char)line[i]))
			i++;
	}
	/* An interface name is a word without '#' followed by white space. */
	size_t w = i;
	while (line[w] && !isspace((unsigned char)line[w]) && line[w] != '#')
		w++;
	if (line[w] != '#' && isspace((unsigned char)line[w])) {
		if (w - i >= 16)
			return bad(d, (int)i + 1, "interface name longer than 15 characters");
		if (iface && iface_n) {
			size_t n = w - i < iface_n - 1 ? w - i : iface_n - 1;
			memcpy(iface, line + i, n);
			iface[n] = 0;
		}
		i = w;
		while (isspace((unsigned char)line[i]))
			i++;
	}
	if (!line[i])
		return bad(d, (int)i + 1, "expected a frame ID#DATA");
	return parse_frame_at(line, i, f, d);
}
