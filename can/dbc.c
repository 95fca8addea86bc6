/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * dbc.c - the DBC catalog: a parser for the subset users write (BO_, SG_
 * with both byte orders and simple multiplexing, VAL_, BA_DEF_/BA_ with
 * GenMsgCycleTime, SIG_VALTYPE_, CM_) and the checks that make a catalog safe
 * to encode with: fields inside the frame, no overlaps, sane ranges.
 *
 * A bad file is answered with file:line:column and what was expected.
 */
#include "can.h"
#include "dbc_lex.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

typedef enum attr_obj { OBJ_NET, OBJ_NODE, OBJ_MSG, OBJ_SIG, OBJ_ENV } attr_obj;
typedef enum attr_type { ATTR_INT, ATTR_HEX, ATTR_FLOAT, ATTR_STRING, ATTR_ENUM } attr_type;

typedef struct attr_def {
	char *name;
	attr_obj obj;
	attr_type type;
	double min, max;
	size_t n_enum;
	double def; /* BA_DEF_DEF_ value for numeric attributes */
	int has_def;
} attr_def;

struct can_dbc {
	size_t n_msgs, cap_msgs;
	can_msgdef *msgs;
	/* open-addressing indexes of msgs by (id, ext) and by name: slot
	 * holds index + 1, 0 is empty; cap_ix a power of two, at most half full */
	size_t cap_ix;
	uint32_t *ix_id, *ix_name;
	size_t n_attrs, cap_attrs;
	attr_def *attrs;
	uint64_t hash;
};

typedef struct parser {
	dbc_lex lx;
	can_dbc *dbc;
	can_diag *d;
	int failed;
} parser;

/* ------------------------------------------------------------ diagnostics */

static int fail_at(parser *ps, int line, int col, const char *fmt, ...)
{
	if (ps->failed)
		return -EINVAL;
	ps->failed = 1;
	ps->d->line = line;
	ps->d->col = col;
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(ps->d->msg, sizeof ps->d->msg, fmt, ap);
	va_end(ap);
	return -EINVAL;
}

/* "expected X, found Y" at the current token. */
static int expected(parser *ps, const char *what)
{
	char found[64];
	dbc_tok_describe(&ps->lx.tok, found, sizeof found);
	return fail_at(ps, ps->lx.tok.line, ps->lx.tok.col, "expected %s, found %s", what, found);
}

void can_diag_print(const can_diag *d, FILE *f)
{
	if (d->line > 0)
		fprintf(f, "%s:%d:%d: error: %s\n", d->file, d->line, d->col, d->msg);
	else
		fprintf(f, "%s: error: %s\n", d->file, d->msg);
}

/* ------------------------------------------------------- token helpers */

static dbc_tok *tok(parser *ps)
{
	return &ps->lx.tok;
}

static void next(parser *ps)
{
	dbc_lex_next(&ps->lx);
}

static int accept_punct(parser *ps, const char *p)
{
	if (dbc_tok_is(tok(ps), TOK_PUNCT, p)) {
		next(ps);
		return 1;
	}
	return 0;
}

static int expect_punct(parser *ps, const char *p, const char *context)
{
	if (accept_punct(ps, p))
		return 0;
	char what[96];
	snprintf(what, sizeof what, "'%s' %s", p, context);
	return expected(ps, what);
}

static char *dup_n(const char *s, size_t n)
{
	char *r = malloc(n + 1);
	if (r) {
		memcpy(r, s, n);
		r[n] = 0;
	}
	return r;
}

/* Take an identifier; *out is malloc'd. */
static int take_ident(parser *ps, char **out, const char *what)
{
	if (tok(ps)->kind != TOK_IDENT)
		return expected(ps, what);
	*out = dup_n(tok(ps)->p, tok(ps)->n);
	if (!*out)
		return -ENOMEM;
	next(ps);
	return 0;
}

/* Take a string literal without its quotes, escapes resolved. */
static int take_string(parser *ps, char **out, const char *what)
{
	dbc_tok *t = tok(ps);
	if (t->kind != TOK_STRING)
		return expected(ps, what);
	char *r = malloc(t->n);
	if (!r)
		return -ENOMEM;
	size_t k = 0;
	for (size_t i = 1; i + 1 < t->n; i++) {
		if (t->p[i] == '\\' && i + 2 < t->n)
			i++;
		r[k++] = t->p[i];
	}
	r[k] = 0;
	*out = r;
	next(ps);
	return 0;
}

static int take_number(parser *ps, double *v, const char *what)
{
	if (tok(ps)->kind != TOK_NUMBER)
		return expected(ps, what);
	*v = tok(ps)->num;
	next(ps);
	return 0;
}

static int take_uint(parser *ps, uint64_t *v, const char *what)
{
	dbc_tok *t = tok(ps);
	if (t->kind != TOK_NUMBER || !t->is_int || t->overflow || t->p[0] == '-')
		return expected(ps, what);
	*v = (uint64_t)t->inum;
	next(ps);
	return 0;
}

static int take_int(parser *ps, int64_t *v, const char *what)
{
	dbc_tok *t = tok(ps);
	if (t->kind != TOK_NUMBER || !t->is_int || t->overflow)
		return expected(ps, what);
	*v = t->inum;
	next(ps);
	return 0;
}

/* Skip to just past the next ';' (for statements this parser ignores). */
static void skip_statement(parser *ps)
{
	while (tok(ps)->kind != TOK_EOF && !dbc_tok_is(tok(ps), TOK_PUNCT, ";"))
		next(ps);
	accept_punct(ps, ";");
}

/* --------------------------------------------------------------- lookups */

static size_t hash_id(uint32_t id, int ext)
{
	uint64_t h = ((uint64_t)id << 1 | (ext ? 1u : 0u)) * 0x9E3779B97F4A7C15ULL;
	return (size_t)(h >> 32);
}

static size_t hash_name(const char *s)
{
	uint64_t h = 0xcbf29ce484222325ULL;
	for (; *s; s++)
		h = (h ^ (unsigned char)*s) * 0x100000001b3ULL;
	return (size_t)(h ^ (h >> 29));
}

/* Lookups by id and by name: a hash index, so that a catalog of many
 * messages parses in linear time (each statement looks its message up). */
const can_msgdef *can_dbc_find_id(const can_dbc *dbc, uint32_t id, int ext)
{
	if (!dbc->cap_ix)
		return NULL;
	for (size_t k = hash_id(id, !!ext) & (dbc->cap_ix - 1);; k = (k + 1) & (dbc->cap_ix - 1)) {
		uint32_t v = dbc->ix_id[k];
		if (!v)
			return NULL;
		const can_msgdef *m = &dbc->msgs[v - 1];
		if (m->id == id && m->ext == !!ext)
			return m;
	}
}

const can_msgdef *can_dbc_find_name(const can_dbc *dbc, const char *name)
{
	if (!dbc->cap_ix || !name)
		return NULL;
	for (size_t k = hash_name(name) & (dbc->cap_ix - 1);; k = (k + 1) & (dbc->cap_ix - 1)) {
		uint32_t v = dbc->ix_name[k];
		if (!v)
			return NULL;
		if (!strcmp(dbc->msgs[v - 1].name, name))
			return &dbc->msgs[v - 1];
	}
}

static void ix_put(can_dbc *dbc, size_t i)
{
	const can_msgdef *m = &dbc->msgs[i];
	size_t k = hash_id(m->id, m->ext) & (dbc->cap_ix - 1);
	while (dbc->ix_id[k])
		k = (k + 1) & (dbc->cap_ix - 1);
	dbc->ix_id[k] = (uint32_t)i + 1;
	k = hash_name(m->name) & (dbc->cap_ix - 1);
	while (dbc->ix_name[k])
		k = (k + 1) & (dbc->cap_ix - 1);
	dbc->ix_name[k] = (uint32_t)i + 1;
}

/* Index message i (its id and name set), growing the index to keep it at
 * most half full. */
static int index_msg(can_dbc *dbc, size_t i)
{
	if (2 * (i + 1) > dbc->cap_ix) {
		size_t cap = dbc->cap_ix ? 2 * dbc->cap_ix : 64;
		uint32_t *a = calloc(cap, sizeof *a), *b = calloc(cap, sizeof *b);
		if (!a || !b) {
			free(a);
			free(b);
			return -ENOMEM;
		}
		free(dbc->ix_id);
		free(dbc->ix_name);
		dbc->ix_id = a, dbc->ix_name = b, dbc->cap_ix = cap;
		for (size_t j = 0; j < i; j++)
			ix_put(dbc, j);
	}
	ix_put(dbc, i);
	return 0;
}

int can_msgdef_sig_index(const can_msgdef *m, const char *name)
{
	for (size_t i = 0; i < m->n_sigs; i++)
		if (!strcmp(m->sigs[i].name, name))
			return (int)i;
	return -1;
}

size_t can_dbc_n_msgs(const can_dbc *dbc)
{
	return dbc->n_msgs;
}

const can_msgdef *can_dbc_msg(const can_dbc *dbc, size_t i)
{
	return i < dbc->n_msgs ? &dbc->msgs[i] : NULL;
}

uint64_t can_dbc_hash(const can_dbc *dbc)
{
	return dbc->hash;
}

const char *can_sig_value_desc(const can_sigdef *s, int64_t v)
{
	for (size_t i = 0; i < s->n_vals; i++)
		if (s->vals[i].value == v)
			return s->vals[i].desc;
	return NULL;
}

/* A message id as written in the file: bit 31 marks an extended id. */
static void split_id(uint64_t raw, uint32_t *id, int *ext)
{
	*ext = (raw & 0x80000000u) != 0;
	*id = (uint32_t)(raw & 0x7fffffffu);
}

/* Parse "id" of a BO_/SG_ reference and find its message. */
static int take_msg_ref(parser *ps, can_msgdef **out)
{
	uint64_t raw = 0;
	int line = tok(ps)->line, col = tok(ps)->col;
	int rc = take_uint(ps, &raw, "a message id");
	if (rc)
		return rc;
	uint32_t id;
	int ext;
	split_id(raw, &id, &ext);
	*out = (can_msgdef *)can_dbc_find_id(ps->dbc, id, ext);
	if (!*out)
		return fail_at(ps, line, col, "no message with id %llu is defined (BO_)",
			       (unsigned long long)raw);
	return 0;
}

static int take_sig_ref(parser *ps, can_msgdef *m, can_sigdef **out)
{
	int line = tok(ps)->line, col = tok(ps)->col;
	char *name = NULL;
	int rc = take_ident(ps, &name, "a signal name");
	if (rc)
		return rc;
	int i = can_msgdef_sig_index(m, name);
	free(name);
	if (i < 0)
		return fail_at(ps, line, col, "message %s has no signal of that name", m->name);
	*out = &m->sigs[i];
	return 0;
}

/* ------------------------------------------------------------ statements */

static int parse_version(parser *ps)
{
	char *s = NULL;
	int rc = take_string(ps, &s, "a version string after VERSION");
	free(s);
	return rc;
}

/* NS_ : followed by indented symbol names; the block ends at the first token
 * that starts a line. */
static int parse_ns(parser *ps)
{
	int rc = expect_punct(ps, ":", "after NS_");
	if (rc)
		return rc;
	while (tok(ps)->kind == TOK_IDENT && tok(ps)->col > 1)
		next(ps);
	return 0;
}

/* BS_: [baudrate : BTR1 , BTR2] */
static int parse_bs(parser *ps)
{
	int line = tok(ps)->line;
	int rc = expect_punct(ps, ":", "after BS_");
	if (rc)
		return rc;
	while (tok(ps)->line == line &&
	       (tok(ps)->kind == TOK_NUMBER || dbc_tok_is(tok(ps), TOK_PUNCT, ":") ||
		dbc_tok_is(tok(ps), TOK_PUNCT, ",")))
		next(ps);
	return 0;
}

/* BU_: node names on the rest of the line. */
static int parse_bu(parser *ps)
{
	int line = tok(ps)->line;
	int rc = expect_punct(ps, ":", "after BU_");
	if (rc)
		return rc;
	while (tok(ps)->kind == TOK_IDENT && tok(ps)->line == line)
		next(ps);
	return 0;
}

static int valid_dlc(uint64_t dlc)
{
	return dlc <= 64 && can_len_valid((unsigned)dlc, 1);
}

static int add_msg(parser *ps, can_msgdef **out)
{
	can_dbc *dbc = ps->dbc;
	if (dbc->n_msgs == dbc->cap_msgs) {
		size_t cap = dbc->cap_msgs ? dbc->cap_msgs * 2 : 16;
		can_msgdef *m = realloc(dbc->msgs, cap * sizeof *m);
		if (!m)
			return -ENOMEM;
		dbc->msgs = m;
		dbc->cap_msgs = cap;
	}
	*out = &dbc->msgs[dbc->n_msgs++];
	memset(*out, 0, sizeof **out);
	(*out)->mux_index = -1;
	return 0;
}

/* BO_ id name: dlc transmitter */
static int parse_bo(parser *ps, can_msgdef **cur)
{
	uint64_t raw = 0, dlc = 0;
	int line = tok(ps)->line, col = tok(ps)->col;
	int rc = take_uint(ps, &raw, "a message id after BO_");
	if (rc)
		return rc;
	uint32_t id;
	int ext;
	split_id(raw, &id, &ext);
	if ((!ext && id > 0x7ff) || (ext && id > 0x1fffffff))
		return fail_at(ps, line, col,
			       "message id %llu is out of range (standard ids are 0..2047; "
			       "extended ids are written with bit 31 set)", (unsigned long long)raw);
	if (can_dbc_find_id(ps->dbc, id, ext))
		return fail_at(ps, line, col, "message id %llu is defined twice",
			       (unsigned long long)raw);
	int name_line = tok(ps)->line, name_col = tok(ps)->col;
	char *name = NULL;
	rc = take_ident(ps, &name, "a message name after the id");
	if (rc)
		return rc;
	if (can_dbc_find_name(ps->dbc, name)) {
		free(name);
		return fail_at(ps, name_line, name_col, "message name is defined twice");
	}
	can_msgdef *m;
	rc = add_msg(ps, &m);
	if (rc) {
		free(name);
		return rc;
	}
	m->id = id;
	m->ext = ext;
	m->name = name;
	m->line = (unsigned)line;
	*cur = m;
	if ((rc = index_msg(ps->dbc, (size_t)(m - ps->dbc->msgs))))
		return rc;
	rc = expect_punct(ps, ":", "after the message name");
	if (rc)
		return rc;
	int dl = tok(ps)->line, dc = tok(ps)->col;
	rc = take_uint(ps, &dlc, "the message length (DLC) in bytes");
	if (rc)
		return rc;
	if (!valid_dlc(dlc))
		return fail_at(ps, dl, dc,
			       "message length %llu is not a CAN length (0..8, or FD 12, 16, 20, 24, 32, 48, 64)",
			       (unsigned long long)dlc);
	m->dlc = (unsigned)dlc;
	return take_ident(ps, &m->transmitter, "the transmitting node (or Vector__XXX)");
}

/* Arrays grow by doubling (when the count reaches a power of two), so that a
 * long list is built in linear time. */
static int pow2(size_t n)
{
	return (n & (n - 1)) == 0;
}

static int add_sig(can_msgdef *m, can_sigdef **out)
{
	can_sigdef *s = m->sigs;
	if (pow2(m->n_sigs)) {
		s = realloc(m->sigs, (m->n_sigs ? 2 * m->n_sigs : 1) * sizeof *s);
		if (!s)
			return -ENOMEM;
	}
	m->sigs = s;
	*out = &s[m->n_sigs++];
	memset(*out, 0, sizeof **out);
	return 0;
}

/* The optional multiplexing mark of an SG_: "M" or "mN". */
static int parse_mux_mark(parser *ps, can_msgdef *m, can_sigdef *s)
{
	dbc_tok *t = tok(ps);
	if (t->kind != TOK_IDENT)
		return 0;
	if (t->n == 1 && t->p[0] == 'M') {
		if (m->mux_index >= 0)
			return fail_at(ps, t->line, t->col,
				       "message %s has a second multiplexor (only one 'M' is allowed)",
				       m->name);
		s->mux = CAN_MUX_SWITCH;
		m->mux_index = (int)(s - m->sigs);
		next(ps);
		return 0;
	}
	if (t->p[0] != 'm' || t->n < 2)
		return 0;
	unsigned v = 0;
	size_t i = 1;
	for (; i < t->n && t->p[i] >= '0' && t->p[i] <= '9' && v < 100000000; i++)
		v = v * 10 + (unsigned)(t->p[i] - '0');
	if (i == t->n) {
		s->mux = CAN_MUX_MUXED;
		s->mux_val = v;
		next(ps);
		return 0;
	}
	if (i > 1 && t->p[i] == 'M')
		return fail_at(ps, t->line, t->col,
			       "extended multiplexing ('m%uM') is not supported; use one multiplexor", v);
	return expected(ps, "':' or a multiplexing mark ('M' or 'mN') after the signal name");
}

/* start|len@order sign */
static int parse_layout(parser *ps, can_sigdef *s)
{
	uint64_t start = 0, len = 0, order = 0;
	int line = tok(ps)->line, col = tok(ps)->col;
	int rc = take_uint(ps, &start, "the start bit");
	if (!rc)
		rc = expect_punct(ps, "|", "between start bit and length");
	int ll = tok(ps)->line, lc = tok(ps)->col;
	if (!rc)
		rc = take_uint(ps, &len, "the signal length in bits");
	if (!rc)
		rc = expect_punct(ps, "@", "before the byte order");
	int ol = tok(ps)->line, oc = tok(ps)->col;
	if (!rc)
		rc = take_uint(ps, &order, "the byte order (0 Motorola or 1 Intel)");
	if (rc)
		return rc;
	if (order > 1)
		return fail_at(ps, ol, oc, "byte order must be 0 (Motorola) or 1 (Intel)");
	if (len < 1 || len > 64)
		return fail_at(ps, ll, lc, "signal length %llu is outside 1..64 bits",
			       (unsigned long long)len);
	if (start > 511)
		return fail_at(ps, line, col, "start bit %llu lies past the largest frame (512 bits)",
			       (unsigned long long)start);
	s->start = (unsigned)start;
	s->len = (unsigned)len;
	s->big_endian = order == 0;
	if (accept_punct(ps, "+"))
		s->is_signed = 0;
	else if (accept_punct(ps, "-"))
		s->is_signed = 1;
	else
		return expected(ps, "'+' (unsigned) or '-' (signed) after the byte order");
	return 0;
}

/* (factor,offset) [min|max] "unit" */
static int parse_scaling(parser *ps, can_sigdef *s)
{
	int rc = expect_punct(ps, "(", "before factor,offset");
	int fl = tok(ps)->line, fc = tok(ps)->col;
	if (!rc)
		rc = take_number(ps, &s->factor, "the factor");
	if (!rc)
		rc = expect_punct(ps, ",", "between factor and offset");
	if (!rc)
		rc = take_number(ps, &s->offset, "the offset");
	if (!rc)
		rc = expect_punct(ps, ")", "after the offset");
	if (!rc)
		rc = expect_punct(ps, "[", "before min|max");
	int ml = tok(ps)->line, mc = tok(ps)->col;
	if (!rc)
		rc = take_number(ps, &s->min, "the minimum");
	if (!rc)
		rc = expect_punct(ps, "|", "between minimum and maximum");
	if (!rc)
		rc = take_number(ps, &s->max, "the maximum");
	if (!rc)
		rc = expect_punct(ps, "]", "after the maximum");
	if (rc)
		return rc;
	if (s->factor == 0.0 || !isfinite(s->factor))
		return fail_at(ps, fl, fc, "the factor must be finite and not zero");
	if (s->min > s->max)
		return fail_at(ps, ml, mc, "the minimum %g is above the maximum %g", s->min, s->max);
	return take_string(ps, &s->unit, "the unit string (\"\" when none)");
}

/* Receivers: node names separated by commas, on the SG_'s line. */
static int parse_receivers(parser *ps, can_sigdef *s, int line)
{
	size_t cap = 64, n = 0;
	char *r = malloc(cap);
	if (!r)
		return -ENOMEM;
	r[0] = 0;
	while (tok(ps)->kind == TOK_IDENT && tok(ps)->line == line) {
		dbc_tok *t = tok(ps);
		if (n + t->n + 2 > cap) {
			cap = (n + t->n + 2) * 2;
			char *g = realloc(r, cap);
			if (!g) {
				free(r);
				return -ENOMEM;
			}
			r = g;
		}
		if (n)
			r[n++] = ',';
		memcpy(r + n, t->p, t->n);
		n += t->n;
		r[n] = 0;
		next(ps);
		if (!accept_punct(ps, ","))
			break;
	}
	s->receivers = r;
	if (n == 0)
		return fail_at(ps, ps->lx.prev_line, ps->lx.prev_col,
			       "expected a receiving node (or Vector__XXX) at the end of the SG_ line");
	return 0;
}

static int parse_sg(parser *ps, can_msgdef *m)
{
	int line = tok(ps)->line;
	int nl = tok(ps)->line, nc = tok(ps)->col;
	char *name = NULL;
	int rc = take_ident(ps, &name, "a signal name after SG_");
	if (rc)
		return rc;
	if (can_msgdef_sig_index(m, name) >= 0) {
		rc = fail_at(ps, nl, nc, "signal %s appears twice in message %s", name, m->name);
		free(name);
		return rc;
	}
	can_sigdef *s;
	rc = add_sig(m, &s);
	if (rc) {
		free(name);
		return rc;
	}
	s->name = name;
	s->line = (unsigned)line;
	rc = parse_mux_mark(ps, m, s);
	if (!rc)
		rc = expect_punct(ps, ":", "after the signal name");
	if (!rc)
		rc = parse_layout(ps, s);
	if (!rc)
		rc = parse_scaling(ps, s);
	if (!rc)
		rc = parse_receivers(ps, s, line);
	return rc;
}

/* CM_ [BU_ n | BO_ id | SG_ id sig | EV_ n] "text" ; */
static int parse_cm(parser *ps)
{
	char **slot = NULL;
	char *tmp = NULL;
	int rc = 0;
	can_msgdef *m;
	can_sigdef *s;
	if (dbc_tok_is(tok(ps), TOK_IDENT, "BO_")) {
		next(ps);
		rc = take_msg_ref(ps, &m);
		slot = rc ? NULL : &m->comment;
	} else if (dbc_tok_is(tok(ps), TOK_IDENT, "SG_")) {
		next(ps);
		rc = take_msg_ref(ps, &m);
		if (!rc)
			rc = take_sig_ref(ps, m, &s);
		slot = rc ? NULL : &s->comment;
	} else if (dbc_tok_is(tok(ps), TOK_IDENT, "BU_") || dbc_tok_is(tok(ps), TOK_IDENT, "EV_")) {
		next(ps);
		rc = take_ident(ps, &tmp, "a node or variable name");
		free(tmp);
		tmp = NULL;
	}
	if (rc)
		return rc;
	rc = take_string(ps, &tmp, "the comment string");
	if (rc)
		return rc;
	if (slot) {
		free(*slot);
		*slot = tmp;
	} else {
		free(tmp);
	}
	return expect_punct(ps, ";", "at the end of CM_");
}

static attr_def *find_attr(can_dbc *dbc, const char *name)
{
	for (size_t i = 0; i < dbc->n_attrs; i++)
		if (!strcmp(dbc->attrs[i].name, name))
			return &dbc->attrs[i];
	return NULL;
}

static int parse_attr_obj(parser *ps, attr_obj *obj)
{
	static const struct {
		const char *kw;
		attr_obj obj;
	} kinds[] = {{"BU_", OBJ_NODE}, {"BO_", OBJ_MSG}, {"SG_", OBJ_SIG}, {"EV_", OBJ_ENV}};
	*obj = OBJ_NET;
	for (size_t i = 0; i < sizeof kinds / sizeof kinds[0]; i++)
		if (dbc_tok_is(tok(ps), TOK_IDENT, kinds[i].kw)) {
			*obj = kinds[i].obj;
			next(ps);
			break;
		}
	return 0;
}

static int parse_attr_type(parser *ps, attr_def *a)
{
	dbc_tok *t = tok(ps);
	if (dbc_tok_is(t, TOK_IDENT, "INT") || dbc_tok_is(t, TOK_IDENT, "HEX") ||
	    dbc_tok_is(t, TOK_IDENT, "FLOAT")) {
		a->type = t->p[0] == 'I' ? ATTR_INT : t->p[0] == 'H' ? ATTR_HEX : ATTR_FLOAT;
		next(ps);
		int rc = take_number(ps, &a->min, "the attribute's minimum");
		if (!rc)
			rc = take_number(ps, &a->max, "the attribute's maximum");
		return rc;
	}
	if (dbc_tok_is(t, TOK_IDENT, "STRING")) {
		a->type = ATTR_STRING;
		next(ps);
		return 0;
	}
	if (dbc_tok_is(t, TOK_IDENT, "ENUM")) {
		a->type = ATTR_ENUM;
		next(ps);
		do {
			char *e = NULL;
			int rc = take_string(ps, &e, "an enumeration value string");
			free(e);
			if (rc)
				return rc;
			a->n_enum++;
		} while (accept_punct(ps, ","));
		return 0;
	}
	return expected(ps, "an attribute type (INT, HEX, FLOAT, STRING or ENUM)");
}

/* BA_DEF_ [BU_|BO_|SG_|EV_] "name" type ; */
static int parse_ba_def(parser *ps)
{
	attr_def a = {0};
	parse_attr_obj(ps, &a.obj);
	int nl = tok(ps)->line, nc = tok(ps)->col;
	int rc = take_string(ps, &a.name, "the attribute name string");
	if (rc)
		return rc;
	if (find_attr(ps->dbc, a.name)) {
		rc = fail_at(ps, nl, nc, "attribute \"%s\" is defined twice", a.name);
		free(a.name);
		return rc;
	}
	can_dbc *dbc = ps->dbc;
	if (dbc->n_attrs == dbc->cap_attrs) {
		size_t cap = dbc->cap_attrs ? dbc->cap_attrs * 2 : 8;
		attr_def *g = realloc(dbc->attrs, cap * sizeof *g);
		if (!g) {
			free(a.name);
			return -ENOMEM;
		}
		dbc->attrs = g;
		dbc->cap_attrs = cap;
	}
	attr_def *slot = &dbc->attrs[dbc->n_attrs++];
	*slot = a;
	rc = parse_attr_type(ps, slot);
	if (rc)
		return rc;
	return expect_punct(ps, ";", "at the end of BA_DEF_");
}

/* An attribute value: a number or a string, checked against its definition. */
static int take_attr_value(parser *ps, const attr_def *a, double *v)
{
	dbc_tok *t = tok(ps);
	int line = t->line, col = t->col;
	*v = 0;
	if (a->type == ATTR_STRING) {
		char *s = NULL;
		int rc = take_string(ps, &s, "a string value");
		free(s);
		return rc;
	}
	if (a->type == ATTR_ENUM && t->kind == TOK_STRING) {
		char *s = NULL;
		int rc = take_string(ps, &s, "an enumeration value");
		free(s);
		return rc;
	}
	int rc = take_number(ps, v, "a numeric attribute value");
	if (rc)
		return rc;
	if ((a->type == ATTR_INT || a->type == ATTR_HEX) && *v != floor(*v))
		return fail_at(ps, line, col, "attribute \"%s\" is an integer; %g is not", a->name, *v);
	if (a->type != ATTR_ENUM && (a->min != 0 || a->max != 0) && (*v < a->min || *v > a->max))
		return fail_at(ps, line, col, "value %g of attribute \"%s\" is outside its range %g..%g",
			       *v, a->name, a->min, a->max);
	if (a->type == ATTR_ENUM && (*v < 0 || *v >= (double)a->n_enum))
		return fail_at(ps, line, col, "attribute \"%s\" has no enumeration value %g", a->name, *v);
	return 0;
}

/* A message's cycle [ms] as an int: 0 (not cyclic) up to an hour. */
#define CYCLE_MAX_MS 3600000.0
static int cycle_ok(parser *ps, int line, int col, double v)
{
	if (!(v >= 0 && v <= CYCLE_MAX_MS))
		return fail_at(ps, line, col, "GenMsgCycleTime %g ms is outside 0..%.0f ms (an hour)", v,
			       CYCLE_MAX_MS);
	return 0;
}

/* BA_DEF_DEF_ "name" value ; */
static int parse_ba_def_def(parser *ps)
{
	int nl = tok(ps)->line, nc = tok(ps)->col;
	char *name = NULL;
	int rc = take_string(ps, &name, "the attribute name string");
	if (rc)
		return rc;
	attr_def *a = find_attr(ps->dbc, name);
	free(name);
	if (!a)
		return fail_at(ps, nl, nc, "attribute default for an attribute not defined by BA_DEF_");
	int vl = tok(ps)->line, vc = tok(ps)->col;
	rc = take_attr_value(ps, a, &a->def);
	if (!rc && !strcmp(a->name, "GenMsgCycleTime"))
		rc = cycle_ok(ps, vl, vc, a->def);
	if (rc)
		return rc;
	a->has_def = 1;
	return expect_punct(ps, ";", "at the end of BA_DEF_DEF_");
}

/* BA_ "name" [BU_ n | BO_ id | SG_ id sig | EV_ n] value ; */
static int parse_ba(parser *ps)
{
	int nl = tok(ps)->line, nc = tok(ps)->col;
	char *name = NULL;
	int rc = take_string(ps, &name, "the attribute name string");
	if (rc)
		return rc;
	attr_def *a = find_attr(ps->dbc, name);
	free(name);
	if (!a)
		return fail_at(ps, nl, nc, "attribute is not defined (no BA_DEF_ for it)");
	attr_obj obj;
	int ol = tok(ps)->line, oc = tok(ps)->col;
	parse_attr_obj(ps, &obj);
	can_msgdef *m = NULL;
	can_sigdef *s = NULL;
	char *tmp = NULL;
	if (obj == OBJ_MSG || obj == OBJ_SIG)
		rc = take_msg_ref(ps, &m);
	if (!rc && obj == OBJ_SIG)
		rc = take_sig_ref(ps, m, &s);
	if (!rc && (obj == OBJ_NODE || obj == OBJ_ENV)) {
		rc = take_ident(ps, &tmp, "a node or variable name");
		free(tmp);
	}
	if (rc)
		return rc;
	if (obj != a->obj)
		return fail_at(ps, ol, oc, "attribute \"%s\" is not defined for this kind of object",
			       a->name);
	double v = 0;
	int vl = tok(ps)->line, vc = tok(ps)->col;
	rc = take_attr_value(ps, a, &v);
	if (rc)
		return rc;
	if (m && !s && !strcmp(a->name, "GenMsgCycleTime")) {
		if ((rc = cycle_ok(ps, vl, vc, v)))
			return rc;
		m->cycle_ms = (int)v;
	}
	return expect_punct(ps, ";", "at the end of BA_");
}

static int add_val(can_sigdef *s, int64_t v, char *desc)
{
	can_valdesc *g = s->vals;
	if (pow2(s->n_vals)) {
		g = realloc(s->vals, (s->n_vals ? 2 * s->n_vals : 1) * sizeof *g);
		if (!g)
			return -ENOMEM;
	}
	s->vals = g;
	g[s->n_vals].value = v;
	g[s->n_vals].desc = desc;
	s->n_vals++;
	return 0;
}

/* VAL_ id sig (n "desc")* ;  (VAL_ of environment variables is skipped) */
static int parse_val(parser *ps)
{
	if (tok(ps)->kind == TOK_IDENT) {
		skip_statement(ps);
		return 0;
	}
	can_msgdef *m;
	can_sigdef *s;
	int rc = take_msg_ref(ps, &m);
	if (!rc)
		rc = take_sig_ref(ps, m, &s);
	if (rc)
		return rc;
	for (size_t i = 0; i < s->n_vals; i++)
		free(s->vals[i].desc);
	free(s->vals);
	s->vals = NULL;
	s->n_vals = 0;
	while (tok(ps)->kind == TOK_NUMBER) {
		int64_t v = 0;
		char *desc = NULL;
		rc = take_int(ps, &v, "an integer raw value");
		if (!rc)
			rc = take_string(ps, &desc, "the value's description string");
		if (!rc)
			rc = add_val(s, v, desc);
		if (rc) {
			free(desc);
			return rc;
		}
	}
	return expect_punct(ps, ";", "or a raw value at the end of VAL_");
}

/* SIG_VALTYPE_ id sig : 1|2 ; */
static int parse_sig_valtype(parser *ps)
{
	can_msgdef *m;
	can_sigdef *s;
	uint64_t t = 0;
	int rc = take_msg_ref(ps, &m);
	if (!rc)
		rc = take_sig_ref(ps, m, &s);
	if (rc)
		return rc;
	accept_punct(ps, ":");
	int line = tok(ps)->line, col = tok(ps)->col;
	rc = take_uint(ps, &t, "the value type (1 float, 2 double)");
	if (rc)
		return rc;
	if (t > 2)
		return fail_at(ps, line, col, "value type must be 0 (integer), 1 (float) or 2 (double)");
	s->valtype = (can_valtype)t;
	unsigned need = t == 1 ? 32 : 64;
	if (t && s->len != need)
		return fail_at(ps, line, col, "signal %s is %u bits; a %s needs %u", s->name, s->len,
			       t == 1 ? "float" : "double", need);
	return expect_punct(ps, ";", "at the end of SIG_VALTYPE_");
}

/* Statements known to DBC that this subset reads past. */
static int is_skipped_keyword(const dbc_tok *t)
{
	static const char *const kw[] = {
		"EV_", "ENVVAR_DATA_", "SGTYPE_", "SGTYPE_VAL_", "BO_TX_BU_", "SIG_GROUP_",
		"BA_DEF_REL_", "BA_REL_", "BA_DEF_DEF_REL_", "BA_DEF_SGTYPE_", "BA_SGTYPE_",
		"CAT_DEF_", "CAT_", "FILTER", "SIG_TYPE_REF_", "VAL_TABLE_", "SIG_VALTYPE_REL_",
		"SG_MUL_VAL_", "NS_DESC_",
	};
	for (size_t i = 0; i < sizeof kw / sizeof kw[0]; i++)
		if (dbc_tok_is(t, TOK_IDENT, kw[i]))
			return 1;
	return 0;
}

static int parse_statement(parser *ps, can_msgdef **cur)
{
	dbc_tok t = *tok(ps);
	if (t.kind != TOK_IDENT)
		return expected(ps, "a DBC keyword (BO_, SG_, CM_, BA_DEF_, BA_, VAL_, ...)");
	if (dbc_tok_is(&t, TOK_IDENT, "SG_MUL_VAL_"))
		return fail_at(ps, t.line, t.col,
			       "extended multiplexing (SG_MUL_VAL_) is not supported");
	next(ps);
	if (dbc_tok_is(&t, TOK_IDENT, "SG_") && !*cur)
		return fail_at(ps, t.line, t.col, "SG_ outside a message (no BO_ before it)");
	if (dbc_tok_is(&t, TOK_IDENT, "SG_"))
		return parse_sg(ps, *cur);
	*cur = NULL; /* any other statement ends the message's signal list */
	static const struct {
		const char *kw;
		int (*fn)(parser *);
	} table[] = {
		{"VERSION", parse_version}, {"NS_", parse_ns}, {"BS_", parse_bs},
		{"BU_", parse_bu}, {"CM_", parse_cm}, {"BA_DEF_", parse_ba_def},
		{"BA_DEF_DEF_", parse_ba_def_def}, {"BA_", parse_ba}, {"VAL_", parse_val},
		{"SIG_VALTYPE_", parse_sig_valtype},
	};
	if (dbc_tok_is(&t, TOK_IDENT, "BO_"))
		return parse_bo(ps, cur);
	for (size_t i = 0; i < sizeof table / sizeof table[0]; i++)
		if (dbc_tok_is(&t, TOK_IDENT, table[i].kw))
			return table[i].fn(ps);
	if (is_skipped_keyword(&t)) {
		skip_statement(ps);
		return 0;
	}
	return fail_at(ps, t.line, t.col, "unknown keyword '%.*s'", (int)(t.n > 40 ? 40 : t.n), t.p);
}

/* ---------------------------------------------------------- validation */

/* Bit position (0 = bit 0 of byte 0) of the i-th bit of s counted from its LSB. */
static unsigned sig_bit_pos(const can_sigdef *s, unsigned i)
{
	if (!s->big_endian)
		return s->start + i;
	/* Motorola: start is the MSB; walk from the MSB down to bit i */
	unsigned pos = s->start;
	for (unsigned k = s->len - 1; k > i; k--)
		pos = (pos % 8 == 0) ? pos + 15 : pos - 1;
	return pos;
}

/* Does every bit of s lie inside a frame of dlc bytes? */
static int sig_fits(const can_sigdef *s, unsigned dlc)
{
	unsigned pos = s->start;
	if (!s->big_endian)
		return s->start + s->len <= dlc * 8;
	for (unsigned k = 0; k < s->len; k++) {
		if (pos >= dlc * 8)
			return 0;
		if (k + 1 < s->len)
			pos = (pos % 8 == 0) ? pos + 15 : pos - 1;
	}
	return 1;
}

static int sigs_may_overlap(const can_sigdef *a, const can_sigdef *b)
{
	if (a->mux == CAN_MUX_MUXED && b->mux == CAN_MUX_MUXED)
		return a->mux_val == b->mux_val;
	return 1;
}

static int overlaps(const can_sigdef *a, const can_sigdef *b)
{
	for (unsigned i = 0; i < a->len; i++) {
		unsigned pa = sig_bit_pos(a, i);
		for (unsigned j = 0; j < b->len; j++)
			if (pa == sig_bit_pos(b, j))
				return 1;
	}
	return 0;
}

static int check_msg(parser *ps, can_msgdef *m)
{
	if (m->n_sigs > CAN_MAX_SIGS) /* what a decoder's buffers hold (can.h) */
		return fail_at(ps, (int)m->line, 1, "message %s has %zu signals, more than %d", m->name,
			       m->n_sigs, CAN_MAX_SIGS);
	for (size_t i = 0; i < m->n_sigs; i++) {
		can_sigdef *s = &m->sigs[i];
		if (!sig_fits(s, m->dlc))
			return fail_at(ps, (int)s->line, 1,
				       "signal %s (start bit %u, %u bits) does not fit in message %s of %u bytes",
				       s->name, s->start, s->len, m->name, m->dlc);
		if (s->mux == CAN_MUX_MUXED && m->mux_index < 0)
			return fail_at(ps, (int)s->line, 1,
				       "signal %s is multiplexed (m%u) but message %s has no multiplexor (M)",
				       s->name, s->mux_val, m->name);
		if (s->mux == CAN_MUX_SWITCH && (s->valtype != CAN_VAL_INT || s->len > 32))
			return fail_at(ps, (int)s->line, 1, "multiplexor %s must be an integer of at most 32 bits",
				       s->name);
		for (size_t j = 0; j < i; j++)
			if (sigs_may_overlap(s, &m->sigs[j]) && overlaps(s, &m->sigs[j]))
				return fail_at(ps, (int)s->line, 1, "signal %s overlaps signal %s in message %s",
					       s->name, m->sigs[j].name, m->name);
	}
	return 0;
}

static int check_catalog(parser *ps)
{
	for (size_t i = 0; i < ps->dbc->n_msgs; i++) {
		int rc = check_msg(ps, &ps->dbc->msgs[i]);
		if (rc)
			return rc;
	}
	return 0;
}

/* Attribute defaults apply to messages that do not set GenMsgCycleTime. */
static void apply_defaults(can_dbc *dbc)
{
	attr_def *a = find_attr(dbc, "GenMsgCycleTime");
	if (!a || !a->has_def)
		return;
	for (size_t i = 0; i < dbc->n_msgs; i++)
		if (dbc->msgs[i].cycle_ms == 0)
			dbc->msgs[i].cycle_ms = (int)a->def;
}

/* ------------------------------------------------------------- the face */

void can_dbc_free(can_dbc *dbc)
{
	if (!dbc)
		return;
	for (size_t i = 0; i < dbc->n_msgs; i++) {
		can_msgdef *m = &dbc->msgs[i];
		for (size_t j = 0; j < m->n_sigs; j++) {
			can_sigdef *s = &m->sigs[j];
			for (size_t k = 0; k < s->n_vals; k++)
				free(s->vals[k].desc);
			free(s->vals);
			free(s->name);
			free(s->unit);
			free(s->receivers);
			free(s->comment);
		}
		free(m->sigs);
		free(m->name);
		free(m->transmitter);
		free(m->comment);
	}
	for (size_t i = 0; i < dbc->n_attrs; i++)
		free(dbc->attrs[i].name);
	free(dbc->attrs);
	free(dbc->msgs);
	free(dbc->ix_id);
	free(dbc->ix_name);
	free(dbc);
}

static uint64_t fnv1a(const char *p, size_t n)
{
	uint64_t h = 0xcbf29ce484222325ULL;
	for (size_t i = 0; i < n; i++) {
		h ^= (unsigned char)p[i];
		h *= 0x100000001b3ULL;
	}
	return h;
}

int can_dbc_parse(const char *text, size_t n, const char *name, can_dbc **out, can_diag *d)
{
	parser ps = {0};
	int rc = 0;
	memset(d, 0, sizeof *d);
	snprintf(d->file, sizeof d->file, "%s", name);
	*out = NULL;
	if (memchr(text, 0, n)) {
		const char *z = memchr(text, 0, n);
		int line = 1;
		for (const char *p = text; p < z; p++)
			line += *p == '\n';
		d->line = line;
		d->col = 1;
		snprintf(d->msg, sizeof d->msg, "a NUL byte: this is not a text DBC file");
		return -EINVAL;
	}
	ps.dbc = calloc(1, sizeof *ps.dbc);
	if (!ps.dbc)
		return -ENOMEM;
	ps.d = d;
	dbc_lex_init(&ps.lx, text, n, name);
	can_msgdef *cur = NULL;
	while (!rc && tok(&ps)->kind != TOK_EOF)
		rc = parse_statement(&ps, &cur);
	if (!rc)
		rc = check_catalog(&ps);
	if (rc) {
		if (rc == -ENOMEM && !ps.failed)
			snprintf(d->msg, sizeof d->msg, "out of memory");
		can_dbc_free(ps.dbc);
		return rc;
	}
	apply_defaults(ps.dbc);
	ps.dbc->hash = fnv1a(text, n);
	*out = ps.dbc;
	return 0;
}

int can_dbc_load(const char *path, can_dbc **out, can_diag *d)
{
	int rc = 0;
	char *buf = NULL;
	size_t n = 0, cap = 0;
	memset(d, 0, sizeof *d);
	snprintf(d->file, sizeof d->file, "%s", path);
	*out = NULL;
	FILE *f = fopen(path, "rb");
	if (!f) {
		rc = -errno;
		snprintf(d->msg, sizeof d->msg, "cannot open: %s", strerror(errno));
		return rc;
	}
	struct stat st;
	if (fstat(fileno(f), &st) == 0 && S_ISDIR(st.st_mode)) {
		rc = -EISDIR;
		snprintf(d->msg, sizeof d->msg, "is a directory, not a catalog");
		goto out;
	}
	if (fstat(fileno(f), &st) == 0 && st.st_size > CAN_DBC_MAX_BYTES) {
		rc = -EFBIG;
		snprintf(d->msg, sizeof d->msg, "%lld bytes: larger than a catalog can be (%d MiB)",
			 (long long)st.st_size, CAN_DBC_MAX_BYTES >> 20);
		goto out;
	}
	for (;;) {
		if (n + 4096 > cap) {
			cap = cap ? cap * 2 : 65536;
			char *g = realloc(buf, cap);
			if (!g) {
				rc = -ENOMEM;
				snprintf(d->msg, sizeof d->msg, "out of memory");
				goto out;
			}
			buf = g;
		}
		size_t got = fread(buf + n, 1, cap - n, f);
		n += got;
		if (got == 0 || n > CAN_DBC_MAX_BYTES)
			break;
	}
	if (ferror(f)) {
		rc = -EIO;
		snprintf(d->msg, sizeof d->msg, "read error: %s", strerror(errno));
		goto out;
	}
	if (n > CAN_DBC_MAX_BYTES) { /* a pipe or a file that grew */
		rc = -EFBIG;
		snprintf(d->msg, sizeof d->msg, "more than %d MiB: larger than a catalog can be",
			 CAN_DBC_MAX_BYTES >> 20);
		goto out;
	}
	rc = can_dbc_parse(buf ? buf : "", n, path, out, d);
out:
	free(buf);
	fclose(f);
	return rc;
}
