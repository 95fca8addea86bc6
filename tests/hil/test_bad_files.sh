#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
#
# Files that are not what a command takes, as a user gives them by mistake:
# each refused with exit status 2 (bad input) and a message naming the file
# (and the line and column where one applies), never exit 0 with nothing
# done, never a crash.  Exit status 1 is kept for what fails at run time.
#
# usage: test_bad_files.sh HIL SOURCE_ROOT
set -u
HIL=$1
ROOT=$2
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
fails=0
pass() { echo "ok   $*"; }
fail() { echo "FAIL $*"; fails=$((fails + 1)); }
# expect2 WHAT PATTERN COMMAND...: exit 2 and PATTERN on stderr
expect2() {
	local what=$1 pat=$2
	shift 2
	"$@" > "$W/out" 2> "$W/err" < /dev/null
	local rc=$?
	if [ $rc = 2 ] && grep -q -- "$pat" "$W/err"; then
		pass "$what: exit 2, '$(head -1 "$W/err")'"
	else
		fail "$what: exit $rc, stderr '$(head -2 "$W/err")', want 2 and '$pat'"
	fi
}
mkdir -p "$W/dir" "$W/rec/can.log" "$W/csvdir/data.csv"
FDBC=$ROOT/configs/fish.dbc
expect2 "dbc decode of a directory" "is a directory, not a log" "$HIL" dbc decode "$FDBC" "$W/dir"
expect2 "dbc decode with a directory for the catalog" "dir: error: is a directory, not a catalog" \
	"$HIL" dbc decode "$W/dir"
printf '(0.000000) vcan0 010#0100000000000000\n(0.001000) vcan0 010#01\0000000000000000\n' > "$W/nul.log"
expect2 "a log line holding a NUL" "nul.log:2:24: error: a NUL byte" "$HIL" dbc decode "$FDBC" "$W/nul.log"
{ printf '(0.000000) vcan0 010#'; head -c 3000 /dev/zero | tr '\0' 0; echo; } > "$W/long.log"
expect2 "a log line of 3000 characters" "long.log:1:1: error: line longer than 1023" \
	"$HIL" dbc decode "$FDBC" "$W/long.log"
expect2 "hil run --check of a directory" "dir: error: is a directory, not a config file" \
	"$HIL" run "$W/dir" --check
expect2 "hil explain of a record whose can.log is a directory" "can.log: error: is a directory" \
	"$HIL" explain --config "$ROOT/configs/fish.yaml" --data "$W/rec"
expect2 "hil explain of a data.csv that is a directory" "data.csv: no data.csv or can.log in the folder" \
	"$HIL" explain --config "$ROOT/configs/fish.yaml" --data "$W/csvdir/data.csv"
expect2 "hil run of a missing config" "cannot open: No such file" "$HIL" run "$W/none.yaml" --check
# a config of 5 MB (a file given by mistake): refused by its size, not read
head -c 5000000 /dev/zero | tr '\0' a > "$W/big.yaml"
expect2 "a config of 5 MB" "larger than a config file can be" "$HIL" run "$W/big.yaml" --check
# a log of more of the catalog's messages than a record holds (512): said, not an empty message
{ cat "$ROOT/configs/manta.dbc"; for i in $(seq 0 599); do
	printf 'BO_ %d Extra%d: 8 MantaPlant\n SG_ X%d : 0|8@1+ (1,0) [0|255] "" MantaCtrl\n\n' \
		$((0x200 + i)) "$i" "$i"; done; } > "$W/wide.dbc"
sed -e "s|^  dbc: .*|  dbc: $W/wide.dbc|" "$ROOT/configs/manta.yaml" > "$W/wide.yaml"
mkdir -p "$W/many"
for i in $(seq 0 599); do printf '(%d.000000) vcan0 %03X#0000000000000000\n' "$i" $((0x200 + i)); done \
	> "$W/many/can.log"
expect2 "a log of 600 of the catalog's messages" "can.log:513:1: error: Extra512: a log of more than 512" \
	"$HIL" explain --config "$W/wide.yaml" --data "$W/many"
echo "bad files: $fails failure(s)"
[ "$fails" = 0 ]
