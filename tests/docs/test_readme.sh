#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
#
# tests/docs/test_readme.sh HIL SOURCE_ROOT - every command README.md shows
# still runs.
#
# The commands are the lines of README.md's ```sh blocks (a line ending in a
# backslash goes on with the next; lines that are only a comment are not
# commands).  Each block runs in order, every command to its end, in one
# fresh temporary directory that holds links to the source tree's configs/,
# controllers/, docs/ and tools/, with HIL's folder first on PATH (as the
# README's `export PATH=$PWD/build/tools:$PATH` gives after the two
# commands); `export` lines carry over to the block's later commands.  A
# command must exit 0 (a pipeline: its last command).
#
# Not run, only checked:
#   - a command ending in `# needs: WHAT` (root, vcan, a terminal, a minute:
#     what an ordinary host or this test's 40 s lack);
#   - the tools/ scripts (they install Debian packages as root and build).
# For these, and for every command that runs, each `hil` in it must name
# subcommands that exist (`hil SUB --help` exits 0 and names them) and
# flags its help names; a tools/ script must exist and name each flag given
# in its usage text; a `hil test` that is not run must pass with `--check`
# added (its scenarios, sets and options read and checked, nothing run).
#
# A misspelt subcommand or a flag that is gone fails the test.
set -uo pipefail
HIL=$(realpath "$1")
ROOT=$(realpath "$2")
README=$ROOT/README.md

W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
for d in configs controllers docs tools; do ln -s "$ROOT/$d" "$W/$d"; done
export PATH="$(dirname "$HIL"):$PATH"

fails=0 ran=0 checked=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }

# ---- the commands: "BLOCK<US>NEEDS<US>COMMAND" lines (US: the unit separator)
cmds=$W/commands.txt
awk '
	/^```sh[ \t]*$/ { inb = 1; blk++; next }
	/^```/ { inb = 0; next }
	!inb { next }
	{
		line = $0
		if (cont != "") { line = cont " " line; cont = "" }
		if (line ~ /\\[ \t]*$/) { sub(/\\[ \t]*$/, "", line); cont = line; next }
		if (line ~ /^[ \t]*(#|$)/) next
		needs = ""
		if (match(line, /#[ \t]*needs:[^#]*$/)) {
			needs = substr(line, RSTART, RLENGTH); sub(/^#[ \t]*needs:[ \t]*/, "", needs)
		}
		sub(/[ \t]+#.*$/, "", line)           # a trailing comment
		sub(/^[ \t]+/, "", line)
		gsub(/[ \t]+/, " ", line)
		print blk "\037" needs "\037" line
	}' "$README" > "$cmds"
[ -s "$cmds" ] || { echo "FAIL: no commands in $README"; exit 1; }
awk -F'\037' '$2 == "" && $3 == "tools/run-tests" { f = 1 } END { exit !f }' "$cmds" || fail "README.md does not give the test command tools/run-tests (CI runs it)"

# ---- checks of one simple command (no pipes): its program, subcommands, flags
check_simple() { # WORDS...
	while [ $# -gt 0 ] && [[ $1 == *=* && $1 != -* ]]; do shift; done   # VAR=value
	[ $# -gt 0 ] || return 0
	local prog=$1; shift
	local flags=() w
	for w in "$@"; do [[ $w == --?* ]] && flags+=("${w%%=*}"); done
	case $prog in
	hil|build/tools/hil)
		local sub=() help
		if [ $# -gt 0 ] && [[ $1 != -* ]]; then
			sub=("$1")
			case $1 in dbc|can|bench|reproduce|campaign)
				[ $# -gt 1 ] && [[ $2 != -* ]] && sub+=("$2") ;;
			esac
		fi
		if ! help=$(hil "${sub[@]}" --help 2>&1); then
			fail "hil ${sub[*]}: no such subcommand (hil ${sub[*]} --help: $(echo "$help" | head -1))"
			return
		fi
		if [ ${#sub[@]} -gt 0 ] && ! grep -qF "hil ${sub[*]}" <<< "$help"; then
			fail "hil ${sub[*]}: its help does not name it"
			return
		fi
		for w in "${flags[@]}"; do
			grep -qE -- "(^|[^A-Za-z0-9-])$w([^A-Za-z0-9-]|$)" <<< "$help" ||
				fail "hil ${sub[*]}: no flag $w (hil ${sub[*]} --help)"
		done ;;
	tools/*)
		[ -x "$ROOT/$prog" ] || { fail "$prog: no such script"; return; }
		for w in "${flags[@]}"; do
			grep -qE -- "(^|[^A-Za-z0-9-])$w([^A-Za-z0-9-]|$)" "$ROOT/$prog" ||
				fail "$prog: no flag $w"
		done ;;
	esac
}

check_command() { # COMMAND
	local part words
	# split at | && || ; &
	while IFS= read -r part; do
		read -ra words <<< "$part"
		check_simple "${words[@]}"
	done < <(sed -E 's/(\|\||&&|[|;&])/\n/g' <<< "$1")
}

# ---- run: a subshell a block, in the temporary directory
log=$W/log
prev=
while IFS=$'\037' read -r blk needs cmd; do
	checked=$((checked + 1))
	check_command "$cmd"
	if [ -n "$needs" ] || [[ $cmd == tools/* ]]; then
		echo "checked: $cmd${needs:+   (needs: $needs)}"
		if [[ $cmd =~ ^hil\ test\  ]] && ! [[ $cmd =~ [\|\;\&] ]]; then
			( cd "$W" && eval "$(cat "$W/env.$blk" 2>/dev/null)" && timeout 60 bash -c "$cmd --check" ) \
				> "$log" 2>&1 || fail "$cmd --check: $(tail -3 "$log")"
		fi
		continue
	fi
	ran=$((ran + 1))
	t0=$(date +%s%N)
	if [[ $cmd == export\ * ]]; then
		# kept for the block's later commands
		( cd "$W" && eval "$cmd" ) > "$log" 2>&1 || fail "$cmd"
		echo "$cmd" >> "$W/env.$blk"
	else
		( cd "$W" && eval "$(cat "$W/env.$blk" 2>/dev/null)" && timeout 120 bash -c "$cmd" ) \
			> "$log" 2>&1 || fail "$cmd (exit $?): $(tail -5 "$log")"
	fi
	echo "ran ($(awk -v a="$t0" -v b="$(date +%s%N)" 'BEGIN { printf "%.1f", (b - a) / 1e9 }') s): $cmd"
done < "$cmds"

echo "README.md: $checked commands, $ran run, $((checked - ran)) checked only; $fails failure(s)"
[ $fails = 0 ]
