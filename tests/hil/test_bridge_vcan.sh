#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
#
# The bridge on a real vcan bus (inside tools/vcan-sandbox): a controller's
# command stream played with its timing, bad frames mixed in, candump beside.
#   - every bad frame is rejected and counted by its reason;
#   - candump captures exactly the frames the recording holds;
#   - the commands stop: the stale response fires within its window;
#   - replaying the recording reproduces state.csv bit for bit.
#
# usage: test_bridge_vcan.sh HIL_EXECUTABLE SOURCE_ROOT
set -u
HIL=$1
ROOT=$2
W=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null; rm -rf "$W"' EXIT
fails=0
pass() { echo "ok   $*"; }
fail() { echo "FAIL $*"; fails=$((fails + 1)); }
# The runs are long (60 s) and are ended, after the traffic and 0.3 s more (300
# ticks: the 50-tick stale window and room), with SIGINT, which stops the loop
# cleanly and writes the recording; a run of fixed length ended before a slow
# sandbox had sent its commands.  finish PID NAME: stops it, checks exit 0.
finish() {
	sleep 0.3
	kill -INT "$1" 2>/dev/null
	wait "$1" || fail "$2 exited $?"
}

# one second of commands: four motors at 200 Hz, the alive counters advancing
awk 'BEGIN { split("L1 L2 R1 R2", m, " ")
	for (k = 0; k < 200; k++) for (i = 1; i <= 4; i++)
		printf "%.3f MotorCmd_%s %s_VoltageCmd=%.3f %s_Mode=VOLTAGE %s_Alive=%d %s_Tick=0\n",
			0.3 + k * 0.005, m[i], m[i], 6 + 2 * sin(6.283 * k * 0.005), m[i], m[i], k % 16, m[i] }' |
	"$HIL" dbc encode "$ROOT/configs/manta.dbc" --batch > "$W/cmds.log" || { echo "FAIL encode"; exit 1; }

stdbuf -oL candump -r 8388608 -L vcan0,0:0,#FFFFFFFF > "$W/candump.log" &
cd_pid=$!
# until candump holds its socket (a loaded machine starts it late), then a moment
for _ in $(seq 1 500); do
	ls -l /proc/$cd_pid/fd 2>/dev/null | grep -q 'socket:' && break
	sleep 0.01
done
sleep 0.3
"$HIL" can dump vcan0 --filter 020:7FF --count 1 --timeout 20 > /dev/null &
ready=$!
"$HIL" run "$ROOT/configs/manta.yaml" --duration 60 --out "$W/run" > "$W/run.txt" 2>&1 &
run_pid=$!
wait $ready     # the bridge is up: its first PlantSync is on the bus
# the bad frames first, then the command stream
cansend vcan0 7FF#00                        # unknown id
cansend vcan0 100#0011                      # MotorCmd_L1 of 2 bytes
cansend vcan0 101#3075010000000000          # L2_VoltageCmd = 30 V, past its 24 V
cansend vcan0 110#0000000000000000          # an Encoder frame: not a command
cansend vcan0 20000004#0010000000000000     # an error frame
# (a player that fails says so: without this a run that applied nothing
# would not tell whether the commands were sent)
"$HIL" can play vcan0 "$W/cmds.log" --timing 2> "$W/play.txt" || fail "can play exited $?: $(cat "$W/play.txt")"
finish $run_pid "hil run"
# candump, a process of its own, may lag on a loaded sandbox: it is stopped
# when it holds as many frames as the recording (or after 30 s)
for _ in $(seq 150); do
	[ "$(wc -l < "$W/candump.log")" -ge "$(wc -l < "$W/run/can.log")" ] && break
	sleep 0.2
done
sleep 0.3
kill $cd_pid; wait $cd_pid 2>/dev/null

m=$W/run/manifest.json
for r in unknown_id wrong_dlc out_of_range not_a_command error_frame; do
	if grep -q "\"$r\": 1[,}]" "$m"; then pass "rejected and counted once: $r"; else fail "reject $r: $(grep rejects "$m")"; fi
done
n_applied=$(grep -c ',applied$' "$W/run/applied.csv")
if [ "$n_applied" = 800 ]; then
	pass "all 800 commands applied"
else
	fail "applied $n_applied of 800 commands ($(grep -c ',rejected$' "$W/run/applied.csv") rejected in the recording)"
	sed 's/^/     run| /' "$W/run.txt"
fi

if diff <(cut -d' ' -f3 "$W/candump.log" | sort) <(cut -d' ' -f3 "$W/run/can.log" | sort) > "$W/d"; then
	pass "candump beside the bridge captured exactly the $(wc -l < "$W/candump.log") frames the recording holds"
else
	fail "candump and the recording differ (<: candump only, >: recording only; the run's send queue: $(grep -E '"tx_unsent"|"socket"' "$W/run/manifest.json" | tr -d '\n')):"
	head -20 "$W/d"
fi

# stale: MotorCmd_L1 (id 100) was last applied at tick a; its stale event must
# come by a + 50 + 1 (its own last frame: on a loaded sandbox a batch's four
# motor frames can be applied on different ticks)
last=$(awk 'NR == FNR { split($3, f, "#"); id[FNR] = f[1]; next }
	FNR > 1 { split($0, c, ","); if (c[3] == "applied" && id[c[1]] == "100") t = c[2] }
	END { print t }' "$W/run/can.log" "$W/run/applied.csv")
stale=$(awk -F, -v a="$last" '$3 == "stale" && $4 == "MotorCmd_L1" && $2 > a { print $2; exit }' "$W/run/events.csv")
if [ -n "$last" ] && [ -n "$stale" ] && [ $((stale - last)) -le 51 ] && [ $((stale - last)) -ge 50 ]; then
	pass "commands stopped at tick $last: stale at tick $stale (window 50 ms)"
else
	fail "stale event: last command at tick $last, stale at ${stale:-none}"
	grep -v reject "$W/run/events.csv" | tail -5; tail -3 "$W/run/applied.csv"; cat "$W/run.txt"
fi

# replay: the same inputs at the same ticks give the same state, bit for bit
"$HIL" run "$ROOT/configs/manta.yaml" --replay "$W/run" --out "$W/replay" > /dev/null 2>&1 || fail "replay failed"
if cmp -s "$W/run/state.csv" "$W/replay/state.csv"; then
	pass "replay reproduced state.csv bit for bit ($(wc -l < "$W/run/state.csv") rows)"
else
	fail "replay differs"; cmp "$W/run/state.csv" "$W/replay/state.csv" | head -2
fi
# a frozen alive counter: frames keep coming, but the board behind them is stuck
awk 'BEGIN { for (k = 0; k < 100; k++)
	printf "%.3f MotorCmd_L1 L1_VoltageCmd=3 L1_Mode=VOLTAGE L1_Alive=7 L1_Tick=0\n", k * 0.005 }' |
	"$HIL" dbc encode "$ROOT/configs/manta.dbc" --batch > "$W/frozen.log"
"$HIL" can dump vcan0 --filter 020:7FF --count 1 --timeout 20 > /dev/null &
ready=$!
"$HIL" run "$ROOT/configs/manta.yaml" --duration 60 --out "$W/frozen" > "$W/frozen.txt" 2>&1 &
run_pid=$!
wait $ready
"$HIL" can play vcan0 "$W/frozen.log" --timing 2> "$W/play.txt" || fail "can play exited $?: $(cat "$W/play.txt")"
finish $run_pid "frozen run"
first=$(awk -F, '$3 == "applied" { print $2; exit }' "$W/frozen/applied.csv")
fz=$(awk -F, -v a="$first" '$3 == "stale" && $4 == "MotorCmd_L1" && $2 > a { print $2; exit }' "$W/frozen/events.csv")
n_app=$(grep -c ',applied$' "$W/frozen/applied.csv")
# the 6th frame with the same counter (its 5th repeat) makes it stale: before
# the stale tick fewer than 6 had come, by its end 6 or more (a starved
# player hands several over in one tick, and the check runs once a tick)
upto=$(awk -F, -v s="${fz:-0}" '$3 == "applied" && $2 <= s { n++ } END { print n + 0 }' "$W/frozen/applied.csv")
before=$(awk -F, -v s="${fz:-0}" '$3 == "applied" && $2 < s { n++ } END { print n + 0 }' "$W/frozen/applied.csv")
if [ -n "$fz" ] && [ "$before" -le 5 ] && [ "$upto" -ge 6 ] && [ "$n_app" -ge 90 ]; then
	pass "alive counter frozen at 7: stale at tick $fz, when the 6th frame had come ($before before it, $upto by its end), while $n_app frames kept coming"
else
	fail "frozen alive: first $first, stale ${fz:-none}, $before frames before it and $upto by its end, applied $n_app"
fi
[ -f "$W/frozen/latency.csv" ] && head -1 "$W/frozen/latency.csv" | grep -q '^us,wake,compute,response$' &&
	pass "latency.csv holds the wake-up, compute and response histograms" || fail "no latency.csv"

# a float command: NaN and infinity rejected as nan, 30 V as out of range, 5 V applied
"$HIL" can dump vcan0 --filter 020:7FF --count 1 --timeout 20 > /dev/null &
ready=$!
"$HIL" run "$ROOT/tests/hil/float.yaml" --duration 60 --out "$W/float" > "$W/float.txt" 2>&1 &
run_pid=$!
wait $ready
cansend vcan0 100#0000C07F00000000          # NaN
cansend vcan0 100#0000807F01000000          # +infinity
cansend vcan0 100#0000F04102000000          # 30 V
cansend vcan0 100#0000A04003000000          # 5 V
finish $run_pid "float run"
if grep -q '"nan": 2,' "$W/float/manifest.json" && grep -q '"out_of_range": 1,' "$W/float/manifest.json" &&
   grep -q '"rx_applied": 1,' "$W/float/manifest.json"; then
	pass "float command: NaN and infinity rejected as nan, 30 V as out of range, 5 V applied"
else
	fail "float rejects: $(grep -E 'rejects|rx_applied' "$W/float/manifest.json")"
fi

echo "bridge on vcan: $fails failure(s)"
[ "$fails" = 0 ]
