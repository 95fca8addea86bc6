/* SPDX-License-Identifier: GPL-3.0-or-later */
/* dbc_lex.c - the DBC tokenizer. */
#include "dbc_lex.h"

#include <ctype.h>
#include <errno.h>
#include <stdlib.h>
#include <string.h>

void dbc_lex_init(dbc_lex *lx, const char *text, size_t n, const char *file)
{
	memset(lx, 0, sizeof *lx);
	lx->text = lx->cur = text;
	lx->end = text + n;
	lx->line = 1;
	lx->col = 1;
	lx->file = file;
	dbc_lex_next(lx);
}

static void advance(dbc_lex *lx)
{
	if (*lx->cur == '\n') {
		lx->line++;
		lx->col = 1;
	} else {
		lx->col++;
	}
	lx->cur++;
}

static void skip_space(dbc_lex *lx)
{
	while (lx->cur < lx->end) {
		char c = *lx->cur;
		if (c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v') {
			advance(lx);
		} else if (c == '/' && lx->cur + 1 < lx->end && lx->cur[1] == '/') {
			while (lx->cur < lx->end && *lx->cur != '\n')
				advance(lx); /* a // comment, as some tools write */
		} else {
			break;
		}
	}
}

static int is_ident_start(char c)
{
	return isalpha((unsigned char)c) || c == '_';
}

static int is_ident_char(char c)
{
	return isalnum((unsigned char)c) || c == '_';
}

/* A number: [+-]digits[.digits][e[+-]digits], or 0x hex. */
static void lex_number(dbc_lex *lx, dbc_tok *t)
{
	const char *s = lx->cur;
	char *endp;
	int hex = 0;
	const char *q = s;
	if (*q == '+' || *q == '-')
		q++;
	if (q + 1 < lx->end && q[0] == '0' && (q[1] == 'x' || q[1] == 'X'))
		hex = 1;
	/* strtod/strtoll need a terminated buffer: copy the candidate. */
	char buf[80];
	size_t n = 0;
	if (*s == '+' || *s == '-')
		buf[n++] = *s;
	while (s + n < lx->end && n < sizeof buf - 1) {
		char c = s[n];
		int sign_of_exp = (c == '+' || c == '-') && !hex &&
				  (s[n - 1] == 'e' || s[n - 1] == 'E');
		if (!isalnum((unsigned char)c) && c != '.' && !sign_of_exp)
			break;
		buf[n++] = c;
	}
	buf[n] = 0;
	t->kind = TOK_NUMBER;
	errno = 0;
	t->num = strtod(buf, &endp);
	size_t used = (size_t)(endp - buf);
	t->is_int = strpbrk(buf, ".eE") == NULL || hex;
	if (hex) {
		errno = 0;
		t->inum = (int64_t)strtoull(buf, &endp, 16);
		used = (size_t)(endp - buf);
		t->num = (double)t->inum;
	} else if (t->is_int) {
		errno = 0;
		long long v = strtoll(buf, &endp, 10);
		if (errno == ERANGE) {
			/* unsigned 64-bit values (raw masks) are still legal */
			errno = 0;
			v = (long long)strtoull(buf, &endp, 10);
			t->overflow = errno == ERANGE || buf[0] == '-';
		}
		t->inum = v;
		used = (size_t)(endp - buf);
	}
	if (used == 0 || used < n) {
		/* "12abc": a malformed number; report it whole */
		t->kind = TOK_BAD;
		used = n;
	}
	for (size_t i = 0; i < used; i++)
		advance(lx);
	t->n = used;
}

static void lex_string(dbc_lex *lx, dbc_tok *t)
{
	advance(lx); /* opening quote */
	while (lx->cur < lx->end && *lx->cur != '"') {
		if (*lx->cur == '\\' && lx->cur + 1 < lx->end)
			advance(lx);
		advance(lx);
	}
	if (lx->cur >= lx->end) {
		t->kind = TOK_BAD; /* unterminated */
		t->n = (size_t)(lx->cur - t->p);
		return;
	}
	advance(lx); /* closing quote */
	t->kind = TOK_STRING;
	t->n = (size_t)(lx->cur - t->p);
}

void dbc_lex_next(dbc_lex *lx)
{
	dbc_tok *t = &lx->tok;
	lx->prev_line = lx->line;
	lx->prev_col = lx->col;
	skip_space(lx);
	memset(t, 0, sizeof *t);
	t->p = lx->cur;
	t->line = lx->line;
	t->col = lx->col;
	if (lx->cur >= lx->end) {
		t->kind = TOK_EOF;
		return;
	}
	char c = *lx->cur;
	char c1 = lx->cur + 1 < lx->end ? lx->cur[1] : 0;
	if (is_ident_start(c)) {
		while (lx->cur < lx->end && is_ident_char(*lx->cur))
			advance(lx);
		t->kind = TOK_IDENT;
		t->n = (size_t)(lx->cur - t->p);
	} else if (isdigit((unsigned char)c) ||
		   ((c == '-' || c == '+' || c == '.') && (isdigit((unsigned char)c1) || c1 == '.'))) {
		lex_number(lx, t);
	} else if (c == '"') {
		lex_string(lx, t);
	} else if (strchr(":;|@+-()[],", c)) {
		advance(lx);
		t->kind = TOK_PUNCT;
		t->n = 1;
	} else {
		advance(lx);
		t->kind = TOK_BAD;
		t->n = 1;
	}
}

int dbc_tok_is(const dbc_tok *t, dbc_tok_kind k, const char *s)
{
	if (t->kind != k)
		return 0;
	if (!s)
		return 1;
	return strlen(s) == t->n && memcmp(s, t->p, t->n) == 0;
}

void dbc_tok_describe(const dbc_tok *t, char *buf, size_t n)
{
	switch (t->kind) {
	case TOK_EOF:
		snprintf(buf, n, "end of file");
		return;
	case TOK_STRING:
		snprintf(buf, n, "a string");
		return;
	case TOK_BAD:
		if (t->n && t->p[0] == '"') {
			snprintf(buf, n, "an unterminated string");
			return;
		}
		break;
	default:
		break;
	}
	int len = (int)(t->n > 40 ? 40 : t->n);
	snprintf(buf, n, "'%.*s'", len, t->p);
}
