#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
#
# The closed loop on a real vcan bus (inside tools/vcan-sandbox): the bridge
# and the reference controllers as separate processes, driven only through
# CAN frames.
#   - the manta reaches its steady speed at 1 Hz / 45 deg (0.37 m/s, 10 %);
#   - lockstep twice gives identical recordings; lockstep with the
#     controller slowed down (stopped and resumed again and again) too;
#   - a fish turn from rest reproduces the plant-level result;
#   - a realtime bench recording of fish D with 5 % less added mass is
#     explained by hil explain with the base model (added_mass named and
#     fitted), its frames put on the ticks its PlantSync frames give;
#   - killing the controller in realtime mode triggers the stale response
#     within its window.
#
# usage: test_closed_loop_vcan.sh HIL MANTA_CTRL FISH_CTRL SOURCE_ROOT
set -u
HIL=$1
MCTRL=$2
FCTRL=$3
ROOT=$4
W=$(mktemp -d)
# a realtime board below the bridge's SCHED_FIFO 80, as on a bench (and as
# tools/demo runs it): on the sandbox's one CPU it is otherwise starved
RT=()
chrt -f 70 true 2>/dev/null && RT=(chrt -f 70)
trap 'kill $(jobs -p) 2>/dev/null; rm -rf "$W"' EXIT
fails=0
pass() { echo "ok   $*"; }
fail() { echo "FAIL $*"; fails=$((fails + 1)); }
MDBC=$ROOT/configs/manta.dbc
FDBC=$ROOT/configs/fish.dbc
SCHED=$ROOT/controllers/schedules
# the manta config with a lockstep time-out long enough that a slowed
# controller on a loaded machine is waited for, not timed out
sed -e "s|^  lockstep_timeout_s:.*|  lockstep_timeout_s: 20|" -e "s|^  dbc: \([^ ]*\).*|  dbc: $ROOT/configs/\1|" \
	"$ROOT/configs/manta.yaml" > "$W/manta.yaml"

# wait_sock PID: until the board holds its CAN socket (at most 5 s), then a
# moment for its bind: on a bus, the bridge's first PlantSync is lost to a
# board that is not listening yet (on a loaded machine the board starts
# late), and lockstep then waits out its time-out for tick 0
wait_sock() {
	for _ in $(seq 1 500); do
		ls -l /proc/$1/fd 2>/dev/null | grep -q 'socket:' && break
		kill -0 $1 2>/dev/null || break
		sleep 0.01
	done
	sleep 0.05
}

# lockstep_run OUT CONFIG CTRL DBC SCHEDULE SECONDS [slow]
lockstep_run() {
	"$4" --iface vcan0 --dbc "$5" --schedule "$6" --mode lockstep 2> "$1.ctrl.txt" &
	local ctrl=$!
	wait_sock $ctrl
	local slower=
	if [ "${8:-}" = slow ]; then
		( while kill -STOP $ctrl 2>/dev/null; do sleep 0.02; kill -CONT $ctrl; sleep 0.01; done ) &
		slower=$!
	fi
	"$HIL" run "$2" --mode lockstep --duration "$7" --out "$1" > "$1.txt" 2>&1
	local rc=$?
	[ -n "$slower" ] && kill $slower 2>/dev/null
	kill -CONT $ctrl 2>/dev/null
	kill $ctrl 2>/dev/null
	wait $ctrl 2>/dev/null
	return $rc
}

# frames without their wall-clock stamps: what the two runs must share
frames() { cut -d' ' -f3 "$1/can.log"; }
# same_start LONG SHORT: SHORT's recording (a shorter run of the same
# lockstep exchange) is LONG's first ticks: its state.csv, applied.csv and
# frames are the first lines of LONG's, line for line
same_start() {
	local f n
	# (the shorter run's answer to its last PlantSync is after_end in its
	# applied.csv, where the longer run applied it)
	for f in state.csv applied.csv; do
		n=$(grep -vc ',after_end$' "$2/$f")
		[ "$n" -gt 1 ] && cmp -s <(head -n "$n" "$1/$f") <(grep -v ',after_end$' "$2/$f") || return 1
	done
	n=$(frames "$2" | wc -l)
	[ "$n" -gt 1 ] && diff -q <(frames "$1" | head -n "$n") <(frames "$2") > /dev/null
}

lockstep_run "$W/a" "$W/manta.yaml" x "$MCTRL" "$MDBC" "$SCHED/manta_forward.sched" 15 ||
	fail "lockstep run a: $(cat "$W/a.txt")"
speed=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i ~ /^vel.u /) c = i; next }
	$1 >= 12 { s += $c; n++ } END { if (n) printf "%.4f", s / n }' "$W/a/state.csv")
if awk -v s="$speed" 'BEGIN { exit !(s >= 0.333 && s <= 0.407) }'; then
	pass "closed loop through CAN only: mean speed over 12-15 s $speed m/s (0.37 within 10 %)"
else
	fail "closed loop speed ${speed:-none} m/s, want 0.37 within 10 %"; tail -3 "$W/a.txt"
fi
timeouts=$(grep -o '"lockstep_timeouts": [0-9]*' "$W/a/manifest.json" | grep -o '[0-9]*$')
[ "${timeouts:-1}" = 0 ] && pass "lockstep: no time-outs" || fail "lockstep time-outs: ${timeouts:-?}"

# the determinism runs are 5 s: what they must share with run a is its first 5 s
lockstep_run "$W/b" "$W/manta.yaml" x "$MCTRL" "$MDBC" "$SCHED/manta_forward.sched" 5 ||
	fail "lockstep run b"
if same_start "$W/a" "$W/b"; then
	pass "lockstep twice: identical state.csv ($(wc -l < "$W/b/state.csv") lines), frames and applied ticks over 5 s"
else
	fail "lockstep runs differ"
fi
lockstep_run "$W/c" "$W/manta.yaml" x "$MCTRL" "$MDBC" "$SCHED/manta_forward.sched" 5 slow ||
	fail "lockstep run c (slowed)"
# a frame lost on a loaded sandbox shows as a lockstep time-out (counted and
# reported by the bridge): that run says nothing of determinism, run it again
tc=$(grep -o '"lockstep_timeouts": [0-9]*' "$W/c/manifest.json" | grep -o '[0-9]*$')
if [ "${tc:-0}" != 0 ]; then
	echo "note: the slowed run had $tc lockstep time-out(s) (a lost frame); running it again"
	rm -rf "$W/c"
	lockstep_run "$W/c" "$W/manta.yaml" x "$MCTRL" "$MDBC" "$SCHED/manta_forward.sched" 5 slow ||
		fail "lockstep run c (slowed, again)"
fi
if same_start "$W/a" "$W/c"; then
	pass "lockstep with the controller stopped and resumed every 30 ms: identical recording"
else
	fail "slowed lockstep run differs (time-outs: $(grep -o '"lockstep_timeouts": [0-9]*' "$W/c/manifest.json"))"
fi

# a fish turn from rest: robot D, wheel at 825 deg/s for 15 s, the turn over those 15 s
lockstep_run "$W/f" "$ROOT/configs/fish.yaml" x "$FCTRL" "$FDBC" "$SCHED/fish_turn.sched" 15 || fail "fish run"
turn=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i ~ /^heading /) c = i; next }
	{ h = $c; if (NR > 2) { d = h - p; while (d > 3.14159265) d -= 6.2831853; while (d < -3.14159265) d += 6.2831853; tot += d } p = h }
	END { printf "%.1f", (tot < 0 ? -tot : tot) * 57.29578 }' "$W/f/state.csv")
want=$("$HIL" reproduce fish --json --quick 2>/dev/null | tr '{' '\n' | grep '"name": "rest.D.dtheta"' |
	grep -o '"model": [-0-9.]*' | cut -d' ' -f2)
if [ -n "$want" ] && awk -v a="$turn" -v b="$want" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= 0.05 * b) }'; then
	pass "fish D turn from rest through CAN: $turn deg, the plant alone gives $want deg"
else
	fail "fish D turn through CAN: ${turn:-none} deg, plant alone ${want:-?} deg"
fi

# a bench recording: robot D whose added mass is 5 % lower, in realtime with
# its controller; the bridge's own can.log stamps frames by the host's clock
# after late wake-ups and skipped ticks.  hil explain with the base model puts
# every frame it sent on the tick its PlantSync frames give, every command on
# the tick its applied.csv says, and finds the change.
sed -e "s|^  params:.*|  params: {gyro_noise.sd_radps: 0.005, sensor.i_noise_a: 0.01}|; s|^  variant:.*|  variant: D|" \
	-e "s|^  dbc: \([^ ]*\).*|  dbc: $ROOT/configs/\1|" "$ROOT/configs/fish.yaml" > "$W/fishD.yaml"
sed "s|^  params: {|  params: {added_mass.scale: 0.95, |" "$W/fishD.yaml" > "$W/fishDam.yaml"
"${RT[@]}" "$FCTRL" --iface vcan0 --dbc "$FDBC" --schedule "$SCHED/fish_swim.sched" --mode realtime 2> "$W/am.ctrl" &
ctrl=$!
wait_sock $ctrl
"$HIL" run "$W/fishDam.yaml" --duration 5 --out "$W/am" > "$W/am.txt" 2>&1 || fail "fish D bench run exited $?"
kill $ctrl 2>/dev/null; wait $ctrl 2>/dev/null
"$HIL" explain --config "$W/fishD.yaml" --data "$W/am" --json > "$W/am.json" 2> "$W/am.err"
am=$(sed -n '/"effects"/,/"candidates"/p' "$W/am.json" | grep -o '"added_mass.scale": [0-9.e-]*' | head -1 | sed 's/.*: //')
overruns=$(grep -o 'overruns [0-9]*' "$W/am.txt" | grep -o '[0-9]*$')
if grep -q "each frame is put on the tick its [0-9]* PlantSync frames give.*each command at the tick the bridge applied it" "$W/am.err" &&
	grep -q '"verdict": "effect"' "$W/am.json" && awk -v a="$am" 'BEGIN { exit !(a > 0.94 && a < 0.96) }'; then
	pass "fish D bench recording ($overruns overruns): frames on their syncs' ticks, added mass fitted $am (0.95)"
else
	fail "fish D bench recording ($overruns overruns, $(grep -o 'stale events [0-9]*' "$W/am.txt")): added mass '${am:-none}', $(grep -o '"verdict": "[a-z]*"' "$W/am.json"); $(grep stamps "$W/am.err")"
	# kept for a look: the record, the configs and what explain said
	keep=$PWD/closed_loop_vcan-failed
	rm -rf "$keep" && mkdir -p "$keep" && cp -r "$W/am" "$W/am.json" "$W/am.err" "$W/am.txt" "$W/am.ctrl" "$W/fishD.yaml" \
		"$W/fishDam.yaml" "$keep/" && echo "     (kept in $keep)"
fi

# realtime: kill the controller, the stale response follows within its window
"${RT[@]}" "$MCTRL" --iface vcan0 --dbc "$MDBC" --schedule "$SCHED/manta_forward.sched" --mode realtime 2> /dev/null &
ctrl=$!
wait_sock $ctrl
"$HIL" can dump vcan0 --filter 020:7FF --count 1 --timeout 20 > /dev/null &
ready=$!
# (a long run, ended with SIGINT 0.5 s after the kill: a run of fixed length
# may end before a slow sandbox gets there)
"$HIL" run "$ROOT/configs/manta.yaml" --duration 60 --out "$W/k" > "$W/k.txt" 2>&1 &
run=$!
wait $ready     # the bridge is ticking: its first PlantSync is on the bus
sleep 1         # the controller drives it for a second
kill -9 $ctrl
sleep 0.5
kill -INT $run
wait $run || fail "realtime run exited $?"
last=$(awk -F, '$3 == "applied" { t = $2 } END { print t }' "$W/k/applied.csv")
stale=$(awk -F, -v a="$last" '$3 == "stale" && $4 == "MotorCmd_L1" && $2 > a { print $2; exit }' "$W/k/events.csv")
# (last >= 500: commands were applied by a running loop, not all at its start)
if [ -n "$last" ] && [ "$last" -ge 500 ] && [ -n "$stale" ] && [ $((stale - last)) -le 51 ]; then
	pass "controller killed: last command at tick $last, stale response at tick $stale (window 50)"
else
	fail "kill: last command $last, stale ${stale:-none}"
fi

echo "closed loop on vcan: $fails failure(s)"
[ "$fails" = 0 ]
