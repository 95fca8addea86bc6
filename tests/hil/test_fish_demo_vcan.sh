#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
#
# The fish's main job, as tools/demo runs it inside the sandbox (one CPU):
# the bridge in realtime with DDS, the reference board, candump and hil
# monitor beside it.  A valid run of it, twice, and once in lockstep:
#   - 0 stale events and 0 snapshots dropped in the DDS ring;
#   - the board in RUN within the bridge's first second, and in RUN in every
#     heartbeat after it (the states its CtrlHeartbeat frames carry, on the
#     ticks the bridge applied them);
#   - the two realtime runs end within 3 deg of each other and of the
#     lockstep run of the same schedule (the realtime runs apply the same
#     commands on the same ticks as far as the board's clock allows).
# A realtime run is held to these figures when it was a valid real-time run
# (its ticks met their deadlines but for loop.miss_budget, as on an idle
# machine); one that was not (a host busy past what the sandbox's one CPU
# can give) must say so: realtime_valid false with why in manifest.json and
# the box atop the summary, and still lose no DDS sample.
#
# usage: test_fish_demo_vcan.sh SOURCE_ROOT BUILD_ROOT
set -u
ROOT=$1
BUILD=$2
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
fails=0
pass() { echo "ok   $*"; }
fail() { echo "FAIL $*"; fails=$((fails + 1)); }

demo() { # NAME [demo options]
	local n=$1
	shift
	"$ROOT/tools/demo" --inside --iface vcan0 --build "$BUILD" --robot fishD --seconds 8 \
		--schedule "$ROOT/controllers/schedules/fish_turn.sched" --out "$W/$n" "$@" > "$W/$n.txt" 2>&1 ||
		fail "demo $n exited $?: $(tail -3 "$W/$n.txt")"
}
heading() { grep -o 'heading [-0-9.]* deg' "$W/$1.txt" | tail -1 | cut -d' ' -f2; }

demo rt1
demo rt2
demo ls --lockstep
valid_runs=()
for n in rt1 rt2; do
	stale=$(grep -o 'stale events [0-9]*' "$W/$n.txt" | grep -o '[0-9]*$')
	drops=$(grep -o '[0-9]* dropped in the ring' "$W/$n.txt" | grep -o '^[0-9]*')
	over=$(grep -o 'overruns [0-9]*' "$W/$n.txt" | grep -o '[0-9]*$')
	if grep -q '"realtime_valid": false' "$W/$n/run/manifest.json" 2> /dev/null; then
		why=$(grep -o '"realtime_invalid_why": "[^"]*"' "$W/$n/run/manifest.json" | cut -d'"' -f4)
		if [ -n "$why" ] && grep -q "NOT A VALID REAL-TIME RUN" "$W/$n.txt" && [ "${drops:-x}" = 0 ]; then
			pass "$n: not a valid real-time run, and it says so ($why); 0 DDS snapshots dropped"
		else
			fail "$n: an invalid real-time run not said in the summary and manifest, or DDS lost '${drops:-?}'"
		fi
		continue
	fi
	valid_runs+=("$n")
	# the board's state in each heartbeat the bridge applied, by tick
	"$BUILD/tools/hil" dbc decode "$ROOT/configs/fish.dbc" "$W/$n/run/can.log" --json 2> /dev/null |
		awk -F'"Ctrl_State":"' '{ s = "-"; if (/"message":"CtrlHeartbeat"/) { split($2, a, "\""); s = a[1] } print NR "," s }' \
		> "$W/$n.states"
	read -r run_tick not_run < <(awk -F, 'NR == FNR { st[$1] = $2; next } FNR > 1 && $3 == "applied" && st[$1] != "-" {
		if (st[$1] == "RUN" && first == "") first = $2
		if (st[$1] != "RUN" && $2 >= 1000) bad++ }
		END { print (first == "" ? "never" : first), bad + 0 }' "$W/$n.states" "$W/$n/run/applied.csv")
	if [ "${stale:-x}" = 0 ] && [ "${drops:-x}" = 0 ]; then
		pass "$n: a valid real-time run ($over overruns): 0 stale events, 0 DDS snapshots dropped"
	else
		fail "$n: stale events '${stale:-?}', ring drops '${drops:-?}' ($over overruns)"
		grep -v overrun "$W/$n/run/events.csv" | head -5
	fi
	if [ "$run_tick" != never ] && [ "$run_tick" -lt 1000 ] && [ "$not_run" = 0 ]; then
		pass "$n: the board's heartbeat says RUN from tick $run_tick, and in every one after tick 1000"
	else
		fail "$n: the board's heartbeat says RUN from tick $run_tick (want < 1000); $not_run after tick 1000 do not"
		cat "$W/$n/controller.txt"
	fi
done
hl=$(heading ls)
hs=() names=
for n in "${valid_runs[@]}"; do hs+=("$(heading "$n")"); names="$names $n"; done
if [ ${#valid_runs[@]} = 0 ]; then
	echo "note: neither realtime run was a valid real-time run on this host: headings not compared"
elif [ -n "$hl" ] && awk -v c="$hl" -v l="${hs[*]}" 'function d(x, y) { return x > y ? x - y : y - x }
		BEGIN { n = split(l, h, " "); for (i = 1; i <= n; i++) { if (h[i] == "" || d(h[i], c) > 3) exit 1
			for (j = 1; j < i; j++) if (d(h[i], h[j]) > 3) exit 1 } }'; then
	pass "final heading: realtime (${names# }) ${hs[*]} deg, lockstep $hl deg (within 3 deg)"
else
	fail "final heading: realtime (${names# }) '${hs[*]}' deg, lockstep '${hl:-?}' deg (want within 3 deg)"
fi
echo "fish demo on vcan: $fails failure(s)"
[ "$fails" = 0 ]
