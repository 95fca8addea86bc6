/* SPDX-License-Identifier: GPL-3.0-or-later */
/* dbc_lex.h - internal: the DBC tokenizer, with line and column of each token. */
#ifndef CAN_DBC_LEX_H
#define CAN_DBC_LEX_H

#include "can.h"

typedef enum dbc_tok_kind {
	TOK_EOF = 0,
	TOK_IDENT,
	TOK_NUMBER,
	TOK_STRING,
	TOK_PUNCT,
	TOK_BAD,
} dbc_tok_kind;

typedef struct dbc_tok {
	dbc_tok_kind kind;
	const char *p;  /* start in the text */
	size_t n;       /* length in the text (strings: with quotes) */
	int line, col;
	int is_int;     /* NUMBER: no '.', no exponent */
	double num;     /* NUMBER: value */
	int64_t inum;   /* NUMBER: value when is_int */
	int overflow;   /* NUMBER: integer did not fit 64 bits */
} dbc_tok;

typedef struct dbc_lex {
	const char *text, *end, *cur;
	int line, col;
	const char *file;
	dbc_tok tok;    /* the current (look-ahead) token */
	int prev_line, prev_col; /* just past the token before it */
} dbc_lex;

void dbc_lex_init(dbc_lex *lx, const char *text, size_t n, const char *file);
/* Advance to the next token; lx->tok holds it. */
void dbc_lex_next(dbc_lex *lx);
int dbc_tok_is(const dbc_tok *t, dbc_tok_kind k, const char *s);
/* Describe the token for a message: "'BO_'", "end of file", "a string". */
void dbc_tok_describe(const dbc_tok *t, char *buf, size_t n);

#endif
