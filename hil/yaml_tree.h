/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * yaml_tree.h - internal: a YAML document as a small tree (maps, sequences,
 * scalars) with the line and column of every node, read with libyaml, so
 * that config errors can name file:line:column and the field.
 */
#ifndef HIL_YAML_TREE_H
#define HIL_YAML_TREE_H

#include <stddef.h>

typedef enum ynode_kind { Y_SCALAR, Y_MAP, Y_SEQ } ynode_kind;

typedef struct ynode ynode;
struct ynode {
	ynode_kind kind;
	int line, col;     /* 1-based */
	char *value;       /* Y_SCALAR */
	size_t n;          /* Y_MAP: pairs (keys[i], vals[i]); Y_SEQ: vals[i] */
	ynode **keys;
	ynode **vals;
};

typedef struct ydiag {
	char file[256];
	int line, col;
	char msg[256];
} ydiag;

/* Parse a YAML file; *root is NULL for an empty document.  -EINVAL with d
 * filled on a syntax error, -errno when the file cannot be read. */
int ytree_load(const char *path, ynode **root, ydiag *d);
void ytree_free(ynode *n);

/* The value of key in map m, or NULL. */
const ynode *ymap_get(const ynode *m, const char *key);

#endif
