#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
#
# The reference controllers as real processes on vcan0 (made by
# tools/vcan-sandbox), with `hil can play` standing in for the plant (in
# lockstep: one tick's frames, then wait for the answer) and candump
# recording the bus:
#   1. manta-ctrl in lockstep: PlantSync + Encoder frames for ticks 100..109;
#      every sync answered by MotorCmd_L1..R2 with Tick = the sync tick, after
#      the sync and before the next; alive counters advancing by one (mod 16);
#      cranks standing still (lagging the reference) -> positive voltage,
#      cranks a quarter turn ahead -> negative; ServoCmd on their 10 ms cycle
#      in simulated time; a heartbeat in RUN.
#   2. fish-ctrl in lockstep: spin at 300 deg/s, wheel at rest -> positive
#      voltage, wheel too fast -> negative, Tick echoed.
#   3. manta-ctrl in realtime: commands with the latest Sync_Tick while the
#      plant talks; when it falls silent: heartbeat SAFE and motors COAST.
#
# usage: test_ctrl_vcan.sh MANTA_CTRL FISH_CTRL HIL SOURCE_ROOT
set -u
MANTA=$1
FISH=$2
HIL=$3
ROOT=$4
MDBC=$ROOT/configs/manta.dbc
FDBC=$ROOT/configs/fish.dbc
W=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null; rm -rf "$W"' EXIT
fails=0
pass() { echo "ok   $*"; }
fail() { echo "FAIL $*"; fails=$((fails + 1)); }
# settle PID: until PID holds its CAN socket (at most 5 s: a loaded machine
# starts it late, and a frame before it is lost to it), then a moment more
settle() {
	for _ in $(seq 1 500); do
		ls -l /proc/$1/fd 2>/dev/null | grep -q 'socket:' && break
		kill -0 $1 2>/dev/null || break
		sleep 0.01
	done
	sleep 0.4
}

command -v candump >/dev/null || { echo "FAIL can-utils missing: candump"; exit 1; }

# wait_pid PID SECONDS: wait for a background process, kill it after SECONDS
wait_pid() {
	local i=0
	while kill -0 "$1" 2>/dev/null && [ $i -lt $(($2 * 10)) ]; do sleep 0.1; i=$((i + 1)); done
	if kill -0 "$1" 2>/dev/null; then kill "$1"; wait "$1" 2>/dev/null; return 124; fi
	wait "$1"
}

# play_lockstep DBC LOG LINES_PER_TICK CAPTURE SIGNAL: a plant in lockstep: send one
# tick's frames (its feedback, then PlantSync), wait until the capture shows the
# command with SIGNAL = that tick (the last motor command), then the next tick.
play_lockstep() {
	local dbc=$1 log=$2 per=$3 cap=$4 sig=$5 n i tick
	n=$(($(wc -l < "$log") / per))
	for i in $(seq 0 $((n - 1))); do
		sed -n "$((i * per + 1)),$(((i + 1) * per))p" "$log" > "$W/tick.log"
		tick=$("$HIL" dbc decode "$dbc" "$W/tick.log" --json | sed -n 's/.*"Sync_Tick":\([0-9]*\).*/\1/p')
		"$HIL" can play vcan0 "$W/tick.log"
		for _ in $(seq 1 100); do
			"$HIL" dbc decode "$dbc" "$cap" --json 2>/dev/null | grep -q "\"$sig\":$tick[,}]" && break
			sleep 0.05
		done
	done
}

# One line per decoded frame: "message key=value ..." (from hil dbc decode --json).
flatten() {
	sed -E 's/.*"message":"([^"]*)","signals":\{([^}]*)\}.*/\1 \2/; s/"//g; s/,/ /g; s/:/=/g'
}

# ------------------------------------------------------------ 1. manta lockstep
printf '0 f=1 beta_l=45 beta_r=45 psi_m=10\n' > "$W/m.sched"
{
	for k in $(seq 0 9); do
		tick=$((100 + k))
		pos=0
		[ $k -ge 5 ] && pos=$((1170 + 4680 * 3))   # a quarter turn (and three turns) ahead (4680 per turn)
		t=$(printf '%d.%03d' $((k / 50)) $(((k * 20) % 1000)))
		for m in L1 L2 R1 R2; do
			echo "$t Encoder_$m ${m}_Position=$pos ${m}_Velocity=0 ${m}_Current=0 ${m}_Alive=$((k % 16))"
		done
		echo "$t PlantSync Sync_Tick=$tick Sync_Period=5000 Sync_Alive=$((k % 16))"
	done
} > "$W/plant.txt"
"$HIL" dbc encode "$MDBC" --batch < "$W/plant.txt" > "$W/plant.log" || fail "building the plant log"

candump -L vcan0 > "$W/m.cap" &
cd_pid=$!
settle $cd_pid
"$MANTA" --iface vcan0 --dbc "$MDBC" --schedule "$W/m.sched" --mode lockstep \
	--duration 0.045 --log "$W/m.csv" 2> "$W/m.err" &
ctl=$!
settle $ctl
play_lockstep "$MDBC" "$W/plant.log" 5 "$W/m.cap" R2_Tick
wait_pid $ctl 10
rc=$?
sleep 0.2
kill $cd_pid; wait $cd_pid 2>/dev/null
"$HIL" dbc decode "$MDBC" "$W/m.cap" --json 2>/dev/null | flatten > "$W/m.txt"
[ $rc = 0 ] && pass "manta-ctrl lockstep ended by itself after --duration 0.045 s of simulated time (10 ticks)" ||
	{ fail "manta-ctrl exit $rc"; cat "$W/m.err"; }

# every sync answered: 4 motor commands with its tick, between it and the next sync
if awk '
	$1 == "PlantSync" { if (cur != "" && n != 4) bad = 1; split($2, a, "="); cur = a[2]; n = 0; syncs++; next }
	$1 ~ /^MotorCmd_/ { for (i = 2; i <= NF; i++) if ($i ~ /_Tick=/) { split($i, a, "="); if (a[2] != cur) bad = 1 }; n++ }
	END { if (n != 4 || syncs != 10) bad = 1; exit bad }' "$W/m.txt"; then
	pass "10 PlantSync ticks, each answered by MotorCmd_L1..R2 with Tick = its tick, before the next sync"
else
	fail "lockstep answers:"; grep -E 'PlantSync|MotorCmd' "$W/m.txt" | head -20
fi

# alive counters advance by one per frame sent, per message
if awk '$1 ~ /^(MotorCmd|ServoCmd|CtrlHeartbeat)/ { for (i = 2; i <= NF; i++) if ($i ~ /_Alive=/) { split($i, a, "=");
		if (($1 in last) && a[2] != (last[$1] + 1) % 16) bad = 1; last[$1] = a[2]; cnt[$1]++ } }
	END { if (cnt["MotorCmd_L1"] != 10) bad = 1; exit bad }' "$W/m.txt"; then
	pass "alive counters advance by one on each frame sent (MotorCmd, ServoCmd, CtrlHeartbeat)"
else
	fail "alive counters:"; grep -E 'MotorCmd_L1' "$W/m.txt"
fi

# voltage signs: lagging -> positive (ticks 100..104), ahead -> negative (105..109)
if awk '$1 ~ /^MotorCmd_/ { v = ""; t = ""; md = ""; for (i = 2; i <= NF; i++) { split($i, a, "=");
		if ($i ~ /_VoltageCmd=/) v = a[2]; if ($i ~ /_Tick=/) t = a[2]; if ($i ~ /_Mode=/) md = a[2] }
		if (md != 1) bad = 1; if (t < 105 && !(v > 0)) bad = 1; if (t >= 105 && !(v < 0)) bad = 1; n++ }
	END { exit bad || n != 40 }' "$W/m.txt"; then
	pass "mode VOLTAGE; cranks lagging their reference -> V > 0, a quarter turn ahead -> V < 0 (all four motors)"
else
	fail "voltage signs:"; grep MotorCmd "$W/m.txt" | head -40
fi

# servo commands on their 10 ms DBC cycle in simulated time: ticks 100, 102, ..., 108
got=$(awk '$1 == "ServoCmd_P1" { for (i = 2; i <= NF; i++) if ($i ~ /_Tick=/) { split($i, a, "="); printf "%s ", a[2] } }' "$W/m.txt")
if [ "$got" = "100 102 104 106 108 " ] && [ "$(grep -c '^ServoCmd_' "$W/m.txt")" = 25 ]; then
	pass "ServoCmd_P1,P2,B1,B2,T every 2nd tick (10 ms at Sync_Period 5 ms), Tick echoed: $got"
else
	fail "servo ticks: '$got'"
fi
if grep -q '^CtrlHeartbeat Ctrl_State=1 ' "$W/m.txt"; then
	pass "heartbeat in RUN: $(grep -m1 '^CtrlHeartbeat' "$W/m.txt")"
else
	fail "no RUN heartbeat"; grep CtrlHeartbeat "$W/m.txt"
fi
if [ "$(wc -l < "$W/m.csv")" = 11 ] && head -1 "$W/m.csv" | grep -q '^t_s,tick,state,f_hz,' &&
   awk -F, 'NR == 2 && $1 == 0.5 && $2 == 100' "$W/m.csv" | grep -q .; then
	pass "--log: a CSV header and one row per tick, simulated time = tick x Sync_Period (0.5 s at tick 100)"
else
	fail "log:"; head -3 "$W/m.csv"
fi

# -------------------------------------------------------------- 2. fish lockstep
printf '0 mode=spin omega=300\n' > "$W/f.sched"
{
	for k in $(seq 1 10); do
		vel=0
		[ $k -gt 5 ] && vel=20
		t=$(printf '0.%03d' $((k * 20)))
		echo "$t Encoder_Wheel Wheel_Position=$((k * 50)) Wheel_Velocity=$vel Wheel_Current=0 Wheel_Alive=$((k % 16))"
		echo "$t PlantSync Sync_Tick=$((k * 5)) Sync_Period=5000 Sync_Alive=$((k % 16))"
	done
} > "$W/fplant.txt"
"$HIL" dbc encode "$FDBC" --batch < "$W/fplant.txt" > "$W/fplant.log" || fail "building the fish plant log"
candump -L vcan0 > "$W/f.cap" &
cd_pid=$!
settle $cd_pid
"$FISH" --iface vcan0 --dbc "$FDBC" --schedule "$W/f.sched" --mode lockstep --duration 0.045 \
	--log "$W/f.csv" 2> "$W/f.err" &
ctl=$!
settle $ctl
play_lockstep "$FDBC" "$W/fplant.log" 2 "$W/f.cap" Wheel_Tick
wait_pid $ctl 10
rc=$?
sleep 0.2
kill $cd_pid; wait $cd_pid 2>/dev/null
"$HIL" dbc decode "$FDBC" "$W/f.cap" --json 2>/dev/null | flatten > "$W/f.txt"
if [ $rc = 0 ] && awk '
	$1 == "PlantSync" { split($2, a, "="); cur = a[2]; next }
	$1 == "MotorCmd_Wheel" { for (i = 2; i <= NF; i++) { split($i, a, "=");
		if ($i ~ /_VoltageCmd=/) v = a[2]; if ($i ~ /_Tick=/) t = a[2] }
		if (t != cur) bad = 1; if (t <= 25 && !(v > 0)) bad = 1; if (t > 25 && !(v < 0)) bad = 1; n++ }
	END { exit bad || n != 10 }' "$W/f.txt"; then
	pass "fish-ctrl lockstep: 10 MotorCmd_Wheel with Tick echoed; wheel slow -> V > 0, too fast -> V < 0"
else
	fail "fish lockstep (exit $rc):"; grep -E 'PlantSync|MotorCmd' "$W/f.txt" | head -20; cat "$W/f.err"
fi
# syncs every 5 plant ticks with Sync_Period 5000 us: one tick is 1 ms
# (the first sync cannot show the spacing: it is read as one tick per sync)
if awk -F, 'NR > 2 { if ($1 + 0 != $2 * 0.001) bad = 1 } NR > 1 { n++ } END { exit bad || n != 10 }' "$W/f.csv"; then
	pass "syncs 5 ticks apart at Sync_Period 5 ms: simulated time = tick x 1 ms ($(sed -n 3p "$W/f.csv" | cut -d, -f1,2))"
else
	fail "fish time base:"; cat "$W/f.csv"
fi

# -------------------------------------------------------------- 3. manta realtime
{
	for k in $(seq 0 19); do
		t=$(printf '0.%03d' $((k * 10)))
		for m in L1 L2 R1 R2; do
			echo "$t Encoder_$m ${m}_Position=0 ${m}_Velocity=0 ${m}_Current=0 ${m}_Alive=$((k % 16))"
		done
		echo "$t PlantSync Sync_Tick=$((500 + k)) Sync_Period=5000 Sync_Alive=$((k % 16))"
	done
} > "$W/rt.txt"
"$HIL" dbc encode "$MDBC" --batch < "$W/rt.txt" > "$W/rt.log" || fail "building the realtime plant log"
candump -L vcan0 > "$W/r.cap" &
cd_pid=$!
settle $cd_pid
# the controller runs until stopped with SIGINT: once it has logged RUN -> SAFE
# after the played plant's silence, or 20 s after the play (a fixed --duration
# ended before a slow sandbox got there).  Its stale window is 500 ms, not
# the default 100: the player, a process of its own in a one-CPU sandbox, can
# be starved for more than 100 ms by a busy host (the board then went SAFE and
# back to RUN in the middle of the play); the silence after the play is what
# must bring SAFE, and it still does.  The played cranks stand still while
# the board drives them: its stall check (250 ms) would go SAFE first, a
# right detection but not this test's, and RUN would last too short for a
# starved board to send a heartbeat in it: --stall-v 0, and the SAFE
# heartbeat must say the silence, not a stall (bit 5): stale plant frames
# (Ctrl_Faults bit 0) or the feedback lost (bit 4, which then stands alone),
# whichever the board's cycle sees first on a busy host
"$MANTA" --iface vcan0 --dbc "$MDBC" --schedule "$W/m.sched" --stale-ms 500 --stall-v 0 2> "$W/r.err" &
ctl=$!
settle $ctl
"$HIL" can play vcan0 "$W/rt.log" --timing
for _ in $(seq 200); do grep -q 'RUN -> SAFE' "$W/r.err" && break; sleep 0.1; done
sleep 0.2
kill -INT $ctl
wait_pid $ctl 10
rc=$?
sleep 0.2
kill $cd_pid; wait $cd_pid 2>/dev/null
"$HIL" dbc decode "$MDBC" "$W/r.cap" --json 2>/dev/null | flatten > "$W/r.txt"
states=$(awk 'BEGIN { prev = "none" } $1 == "CtrlHeartbeat" { split($2, a, "="); s = a[2]; if (s != prev) printf "%s ", s; prev = s }' "$W/r.txt")
last=$(grep '^MotorCmd_L1' "$W/r.txt" | tail -1)
ticks=$(awk '$1 == "MotorCmd_L1" { for (i = 2; i <= NF; i++) if ($i ~ /_Tick=/) { split($i, a, "="); if (a[2] >= 500) n++ } } END { print n + 0 }' "$W/r.txt")
faults=$(grep '^CtrlHeartbeat' "$W/r.txt" | tail -1 | grep -o 'Ctrl_Faults=[0-9]*' | cut -d= -f2)
if [ $rc = 0 ] && [ "$states" = "0 1 2 " ] && echo "$last" | grep -q 'L1_Mode=0 ' && [ "$ticks" -gt 5 ] &&
   grep -q 'RUN -> SAFE' "$W/r.err" && [ $(( ${faults:-32} & 32 )) = 0 ] && [ $(( ${faults:-0} & 17 )) != 0 ]; then
	pass "realtime: heartbeat INIT -> RUN -> SAFE when the plant fell silent (Ctrl_Faults $faults: stale plant frames or feedback lost), motors COAST, $ticks commands echoing Sync_Tick"
else
	fail "realtime (exit $rc): states '$states', last '$last', ticks $ticks, Ctrl_Faults '$faults'"; cat "$W/r.err"
fi

# ------------------------------- 4. fish realtime: the stall check on the plant's clock
# A still wheel the board drives: 1.2 s of feedback, a frame pair every 10 ms.
# At the plant's own pace (its syncs say 10 ms pass between frames) that is a
# stall (250 ms); from a plant fallen behind the board's clock (a starved
# host: 1 ms of the plant's time between frames, 120 ms in all) it is not:
# the check counts the plant's time, not the board's.  The silence after the
# play brings SAFE either as stale plant frames (Ctrl_Faults bit 0) or as the
# encoder's feedback lost (bit 4, which then stands alone), whichever the
# board's cycle sees first: a busy host decides that, so either is right.
printf '0 mode=spin omega=825\n' > "$W/fs.sched"
rt_stall() {   # NAME MS_PER_FRAME: the board's stderr in $W/NAME.err, its last heartbeat's faults echoed
	{
		for k in $(seq 0 119); do
			t=$(awk -v k=$k 'BEGIN { printf "%.3f", k * 0.01 }')
			echo "$t Encoder_Wheel Wheel_Position=0 Wheel_Velocity=0 Wheel_Current=0 Wheel_Alive=$((k % 16))"
			echo "$t PlantSync Sync_Tick=$((1000 + k * $2)) Sync_Period=$((1000 * $2)) Sync_Alive=$((k % 16))"
		done
	} > "$W/$1.txt"
	"$HIL" dbc encode "$FDBC" --batch < "$W/$1.txt" > "$W/$1.log" || echo "FAIL building $1.log"
	candump -L vcan0 > "$W/$1.cap" &
	local cdp=$!
	settle $cdp
	"$FISH" --iface vcan0 --dbc "$FDBC" --schedule "$W/fs.sched" --mode realtime --stale-ms 500 2> "$W/$1.err" &
	local b=$!
	settle $b
	"$HIL" can play vcan0 "$W/$1.log" --timing
	for _ in $(seq 100); do grep -q 'RUN -> SAFE' "$W/$1.err" && break; sleep 0.1; done
	sleep 0.2
	kill -INT $b
	wait_pid $b 10 > /dev/null
	kill $cdp; wait $cdp 2>/dev/null
	"$HIL" dbc decode "$FDBC" "$W/$1.cap" --json 2>/dev/null | flatten | grep '^CtrlHeartbeat' | tail -1 |
		grep -o 'Ctrl_Faults=[0-9]*' | cut -d= -f2
}
fa=$(rt_stall own 10)
fb=$(rt_stall starved 1)
if grep -q 'wheel fault stall' "$W/own.err" && [ $(( ${fa:-0} & 32 )) = 32 ] &&
   ! grep -q 'wheel fault' "$W/starved.err" && grep -q 'RUN -> SAFE' "$W/starved.err" &&
   [ $(( ${fb:-32} & 32 )) = 0 ] && [ $(( ${fb:-0} & 17 )) != 0 ]; then
	pass "stall by the plant's clock: a still wheel over 1.2 s of the plant's time latched (Ctrl_Faults $fa), over 120 ms of it (a plant behind the board's clock) not: SAFE by the silence after (Ctrl_Faults $fb: stale or feedback lost)"
else
	fail "stall by the plant's clock: own pace Ctrl_Faults '$fa', starved '$fb'"; cat "$W/own.err" "$W/starved.err"
fi

echo "controllers on vcan: $fails failure(s)"
[ "$fails" = 0 ]
