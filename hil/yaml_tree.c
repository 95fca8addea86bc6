/* SPDX-License-Identifier: GPL-3.0-or-later */
/* yaml_tree.c - libyaml's event stream folded into a tree with positions. */
#include "yaml_tree.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <yaml.h>

void ytree_free(ynode *n)
{
	if (!n)
		return;
	for (size_t i = 0; i < n->n; i++) {
		if (n->keys)
			ytree_free(n->keys[i]);
		ytree_free(n->vals[i]);
	}
	free(n->keys);
	free(n->vals);
	free(n->value);
	free(n);
}

static ynode *new_node(ynode_kind k, const yaml_mark_t *m)
{
	ynode *n = calloc(1, sizeof *n);
	if (n) {
		n->kind = k;
		n->line = (int)m->line + 1;
		n->col = (int)m->column + 1;
	}
	return n;
}

static int append(ynode *parent, ynode *key, ynode *val)
{
	ynode **v = realloc(parent->vals, (parent->n + 1) * sizeof *v);
	if (!v)
		return -ENOMEM;
	parent->vals = v;
	if (parent->kind == Y_MAP) {
		ynode **k = realloc(parent->keys, (parent->n + 1) * sizeof *k);
		if (!k)
			return -ENOMEM;
		parent->keys = k;
		k[parent->n] = key;
	}
	v[parent->n++] = val;
	return 0;
}

/* Deeper than this is no robot config: refused (the parser recurses). */
#define YTREE_MAX_DEPTH 64
/* Nor is a file larger than this (libyaml would take several times it). */
#define YTREE_MAX_BYTES (4L << 20)

typedef struct builder {
	yaml_parser_t p;
	ydiag *d;
	const char *path;
	int depth;
} builder;

static int fail(builder *b, const yaml_mark_t *m, const char *msg)
{
	b->d->line = (int)m->line + 1;
	b->d->col = (int)m->column + 1;
	snprintf(b->d->msg, sizeof b->d->msg, "%s", msg);
	return -EINVAL;
}

/* The parser's own error.  A reader error (a NUL, a byte that is not
 * UTF-8, a read that failed) carries a byte offset, not a mark: its line
 * and column are counted from the file. */
static int fail_parser(builder *b)
{
	const char *what = b->p.problem ? b->p.problem : "YAML syntax error";
	if (b->p.error != YAML_READER_ERROR)
		return fail(b, &b->p.problem_mark, what);
	yaml_mark_t m = {0};
	FILE *f = fopen(b->path, "rb");
	for (size_t i = 0; f && i < b->p.problem_offset; i++) {
		int c = fgetc(f);
		if (c == EOF)
			break;
		if (c == '\n')
			m.line++, m.column = 0;
		else if ((c & 0xc0) != 0x80) /* a character, not a UTF-8 continuation */
			m.column++;
	}
	if (f)
		fclose(f);
	char msg[160];
	if (b->p.problem_value >= 0)
		snprintf(msg, sizeof msg, "%s (byte 0x%02X at offset %zu)", what, (unsigned)b->p.problem_value & 0xff,
			 b->p.problem_offset);
	else
		snprintf(msg, sizeof msg, "%s (at offset %zu)", what, b->p.problem_offset);
	return fail(b, &m, msg);
}

static int parse_node(builder *b, yaml_event_t *ev, ynode **out);

/* Children of a map or sequence until its end event. */
static int parse_children(builder *b, ynode *n, yaml_event_type_t end)
{
	for (;;) {
		yaml_event_t ev;
		if (!yaml_parser_parse(&b->p, &ev))
			return fail_parser(b);
		if (ev.type == end) {
			yaml_event_delete(&ev);
			return 0;
		}
		ynode *key = NULL, *val = NULL;
		int rc = parse_node(b, &ev, n->kind == Y_MAP ? &key : &val);
		if (!rc && n->kind == Y_MAP) {
			if (key->kind != Y_SCALAR) {
				rc = fail(b, &ev.start_mark, "a map key must be a plain word");
			} else {
				yaml_event_t ev2;
				if (!yaml_parser_parse(&b->p, &ev2))
					rc = fail_parser(b);
				else {
					rc = parse_node(b, &ev2, &val);
					yaml_event_delete(&ev2);
				}
				if (!rc && ymap_get(n, key->value))
					rc = fail(b, &ev.start_mark, "this key appears twice in its map");
			}
		}
		yaml_event_delete(&ev);
		if (!rc)
			rc = append(n, key, val);
		if (rc) {
			ytree_free(key);
			ytree_free(val);
			return rc;
		}
	}
}

static int parse_node(builder *b, yaml_event_t *ev, ynode **out)
{
	*out = NULL;
	switch (ev->type) {
	case YAML_SCALAR_EVENT: {
		ynode *n = new_node(Y_SCALAR, &ev->start_mark);
		if (!n || !(n->value = strdup((const char *)ev->data.scalar.value))) {
			free(n);
			return -ENOMEM;
		}
		*out = n;
		return 0;
	}
	case YAML_MAPPING_START_EVENT:
	case YAML_SEQUENCE_START_EVENT: {
		int map = ev->type == YAML_MAPPING_START_EVENT;
		if (b->depth == YTREE_MAX_DEPTH)
			return fail(b, &ev->start_mark, "nested more than 64 levels deep: not a robot config");
		ynode *n = new_node(map ? Y_MAP : Y_SEQ, &ev->start_mark);
		if (!n)
			return -ENOMEM;
		b->depth++;
		int rc = parse_children(b, n, map ? YAML_MAPPING_END_EVENT : YAML_SEQUENCE_END_EVENT);
		b->depth--;
		if (rc) {
			ytree_free(n);
			return rc;
		}
		*out = n;
		return 0;
	}
	case YAML_ALIAS_EVENT:
		return fail(b, &ev->start_mark, "anchors and aliases are not used in robot configs");
	default:
		return fail(b, &ev->start_mark, "unexpected YAML structure");
	}
}

int ytree_load(const char *path, ynode **root, ydiag *d)
{
	builder b = {.d = d, .path = path};
	int rc = 0, done = 0;
	memset(d, 0, sizeof *d);
	snprintf(d->file, sizeof d->file, "%s", path);
	*root = NULL;
	FILE *f = fopen(path, "rb");
	if (!f) {
		rc = -errno;
		snprintf(d->msg, sizeof d->msg, "cannot open: %s", strerror(errno));
		return rc;
	}
	struct stat st;
	if (fstat(fileno(f), &st) == 0 && S_ISDIR(st.st_mode)) {
		fclose(f);
		snprintf(d->msg, sizeof d->msg, "is a directory, not a config file");
		return -EISDIR;
	}
	if (fstat(fileno(f), &st) == 0 && st.st_size > YTREE_MAX_BYTES) {
		fclose(f);
		snprintf(d->msg, sizeof d->msg, "%lld bytes: larger than a config file can be (%ld)",
			 (long long)st.st_size, YTREE_MAX_BYTES);
		return -EFBIG;
	}
	yaml_parser_initialize(&b.p);
	yaml_parser_set_input_file(&b.p, f);
	while (!rc && !done) {
		yaml_event_t ev;
		if (!yaml_parser_parse(&b.p, &ev)) {
			rc = fail_parser(&b);
			break;
		}
		if (ev.type == YAML_STREAM_END_EVENT)
			done = 1;
		else if (ev.type == YAML_MAPPING_START_EVENT || ev.type == YAML_SEQUENCE_START_EVENT ||
			 ev.type == YAML_SCALAR_EVENT) {
			if (*root)
				rc = fail(&b, &ev.start_mark, "one document per config file");
			else
				rc = parse_node(&b, &ev, root);
		}
		yaml_event_delete(&ev);
	}
	yaml_parser_delete(&b.p);
	fclose(f);
	if (rc) {
		ytree_free(*root);
		*root = NULL;
	}
	return rc;
}

const ynode *ymap_get(const ynode *m, const char *key)
{
	if (!m || m->kind != Y_MAP)
		return NULL;
	for (size_t i = 0; i < m->n; i++)
		if (!strcmp(m->keys[i]->value, key))
			return m->vals[i];
	return NULL;
}
