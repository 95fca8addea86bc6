#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
#
# Lockstep with the bridge and the board polling for each other without
# sleeping first (loop.lockstep_spin_us: 50) against sleeping at once (0, the
# default): the same run either way.  state.csv, applied.csv and events.csv
# byte for byte, can.log line for line but its wall-clock stamps, on a
# fault-free manta swim and a fish whose wheel commands the fault layer
# delays; the built-in board told to spin (its --spin-us, which it says it
# took), a --ctrl command told by HIL_SPIN_US.  Bad values are refused: the
# config's naming the key and its line, the board's naming the option.
#
# usage: test_lockstep_spin.sh HIL SOURCE_ROOT
set -u
HIL=$1
ROOT=$2
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
fails=0
pass() { echo "ok   $*"; }
fail() { echo "FAIL $*"; fails=$((fails + 1)); }

for v in 0 50; do
	mkdir -p "$W/$v"
	cp "$ROOT/configs/fish.yaml" "$ROOT/configs/fish.dbc" "$ROOT/configs/manta.yaml" "$ROOT/configs/manta.dbc" "$W/$v/"
	sed -i "s/^  lockstep_timeout_s: 2\$/  lockstep_timeout_s: 2\n  lockstep_spin_us: $v/" "$W/$v/fish.yaml" "$W/$v/manta.yaml"
	cat > "$W/$v/swim.yaml" <<EOS
scenario: {name: swim, config: manta.yaml, schedule: $ROOT/controllers/schedules/manta_pivot.sched, mode: lockstep, duration_s: 6, seed: 11}
EOS
	cat > "$W/$v/delay.yaml" <<EOS
scenario: {name: delay, config: fish.yaml, schedule: $ROOT/controllers/schedules/fish_swim.sched, mode: lockstep, duration_s: 4, seed: 24}
faults:
  - {name: slow_bus, kind: bus.delay, message: MotorCmd_Wheel, direction: rx, at_s: 1, params: {delay_s: 0.0123, jitter_s: 0.004}}
EOS
	for s in swim delay; do
		"$HIL" test "$W/$v/$s.yaml" --out "$W/$v/out_$s" > "$W/$v/$s.txt" 2>&1 || fail "spin $v: $s exited $?: $(tail -3 "$W/$v/$s.txt")"
	done
done
grep -q "spin_us" "$W/50/manta.yaml" || fail "the config was not changed (no lockstep_timeout_s line?)"
for s in swim delay; do
	a=$W/0/out_$s b=$W/50/out_$s same=1
	for f in state.csv applied.csv events.csv; do
		cmp -s "$a/$f" "$b/$f" || { same=0; echo "     $f differs"; }
	done
	cmp -s <(sed 's/^([0-9.]*) //' "$a/can.log") <(sed 's/^([0-9.]*) //' "$b/can.log") || { same=0; echo "     can.log differs"; }
	lines=$(wc -l < "$b/can.log")
	[ $same = 1 ] && [ "$lines" -gt 1000 ] && pass "$s: polled for 50 us before sleeping, the same run ($lines can.log lines, state, applied, events)" ||
		fail "$s: $([ $same = 1 ] && echo same || echo differ), $lines can.log lines"
	# the board was given it (and not without it)
	grep -q "lockstep: polling 50 us for each sync" "$b/controller.txt" && ! grep -q "polling" "$a/controller.txt" &&
		pass "$s: the board polled 50 us with it, not at all without" ||
		fail "$s: the board's word: '$(grep polling "$b/controller.txt")' / without: '$(grep polling "$a/controller.txt")'"
done
# the board was told: a --ctrl command sees HIL_SPIN_US
cat > "$W/50/env.yaml" <<EOS
scenario: {name: env, config: manta.yaml, schedule: $ROOT/controllers/schedules/manta_pivot.sched, mode: lockstep, duration_s: 0.1, seed: 11}
EOS
"$HIL" test "$W/50/env.yaml" --ctrl 'echo "spin=$HIL_SPIN_US" > '"$W"'/env.txt' --out "$W/50/out_env" > /dev/null 2>&1
grep -qx "spin=50" "$W/env.txt" 2>/dev/null && pass "a --ctrl command gets HIL_SPIN_US=50" ||
	fail "HIL_SPIN_US: '$(cat "$W/env.txt" 2>/dev/null)'"
# bad values
sed 's/lockstep_spin_us: 50/lockstep_spin_us: -3/' "$W/50/manta.yaml" > "$W/50/bad.yaml"
"$HIL" run "$W/50/bad.yaml" --duration 0.1 --out "$W/badrun" > "$W/bad.txt" 2>&1
rc=$?
line=$(grep -n "lockstep_spin_us" "$W/50/bad.yaml" | cut -d: -f1)
[ $rc = 2 ] && grep -q "bad.yaml:$line:.*loop.lockstep_spin_us" "$W/bad.txt" && pass "loop.lockstep_spin_us: -3 refused, naming bad.yaml:$line" ||
	fail "bad spin: exit $rc, '$(head -2 "$W/bad.txt")'"
sed 's/lockstep_spin_us: 50/lockstep_spin_us: 100001/' "$W/50/manta.yaml" > "$W/50/big.yaml"
"$HIL" run "$W/50/big.yaml" --duration 0.1 --out "$W/bigrun" > "$W/big.txt" 2>&1
rc=$?
[ $rc = 2 ] && grep -q "big.yaml:$line:.*loop.lockstep_spin_us" "$W/big.txt" && pass "loop.lockstep_spin_us: 100001 refused (past 100000)" ||
	fail "spin 100001: exit $rc, '$(head -2 "$W/big.txt")'"
board=$(dirname "$HIL")/../controllers/manta-ctrl
[ -x "$board" ] || board=$(dirname "$HIL")/manta-ctrl
for v in abc -1 100001; do
	"$board" --spin-us "$v" --check > "$W/bb.txt" 2>&1
	rc=$?
	[ $rc = 2 ] && grep -q -- "--spin-us: expected microseconds from 0 to 100000, got '$v'" "$W/bb.txt" &&
		pass "the board refuses --spin-us $v (exit 2, naming the option)" ||
		fail "board --spin-us $v: exit $rc, '$(cat "$W/bb.txt")'"
done
[ $fails = 0 ] && { echo "all passed"; exit 0; }
echo "$fails failed"
exit 1
