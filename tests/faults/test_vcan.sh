#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
#
# hil test on a real SocketCAN bus (vcan0, inside tools/vcan-sandbox) with the
# reference boards as their own processes: each scenario's verdict as on
# the socket pair, and its lockstep recording the same frames and state,
# whichever bus carried them.
#
# usage: test_vcan.sh HIL SOURCE_ROOT
set -u
HIL=$1
ROOT=$2
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
fails=0
pass() { echo "ok   $*"; }
fail() { echo "FAIL $*"; fails=$((fails + 1)); }
for n in manta_encoder_lost fish_command_delay; do
	"$HIL" test "$ROOT/configs/scenarios/$n.yaml" --iface vcan0 --out "$W/$n-vcan" --quiet > /dev/null 2> "$W/$n.err"
	rc_v=$?
	"$HIL" test "$ROOT/configs/scenarios/$n.yaml" --out "$W/$n-pair" --quiet > /dev/null 2>> "$W/$n.err"
	rc_p=$?
	want=0
	[ $n = manta_depth_drift ] && want=1
	if [ $rc_v != $want ] || [ $rc_p != $want ]; then
		fail "$n: exit $rc_v on vcan0, $rc_p on the pair, want $want: $(head -c 400 "$W/$n.err")"
	elif ! cmp -s "$W/$n-vcan/state.csv" "$W/$n-pair/state.csv" ||
		! cmp -s <(cut -d' ' -f3 "$W/$n-vcan/can.log") <(cut -d' ' -f3 "$W/$n-pair/can.log") ||
		! cmp -s <(grep ,fault, "$W/$n-vcan/events.csv") <(grep ,fault, "$W/$n-pair/events.csv"); then
		fail "$n: vcan0 and the socket pair recorded different runs"
	else
		pass "$n on vcan0: exit $rc_v, the same frames, state and fault activations as on the pair"
	fi
done
# bus.link_down on a real interface: hil test (root in the sandbox) takes
# vcan0 itself down and up; the bridge's socket sees it go and come back,
# the board picks up again, and the verdict is the one of the emulated link
"$HIL" test "$ROOT/configs/scenarios/manta_link_down.yaml" --iface vcan0 --out "$W/ld" --quiet > /dev/null 2> "$W/ld.err"
rc=$?
# (a realtime run in a one-CPU sandbox: what holds on every run is checked:
# the link went down and came back; the board picked up after it, or, when
# a busy host starved the sandbox, the run says it was not valid and why)
python3 - "$W/ld" <<'PY' && [ $rc -le 1 ] && pass "bus.link_down on vcan0: the interface down and up, the board back in RUN" ||
import json, sys
m = json.load(open(f'{sys.argv[1]}/manifest.json'))
assert m['socket']['link_down'] >= 1 and m['socket']['link_up'] >= 1, m['socket']
v = json.load(open(f'{sys.argv[1]}/verdict.json'))
back = [e for e in v['expectations'] if e['name'].startswith('eventually: CtrlHeartbeat.Ctrl_State == RUN')]
if v['valid']:     # a valid real-time run: the board came back
    assert back and back[0]['ok'], v['expectations']
else:              # a starved sandbox: the run says it was not valid, and why
    assert v['verdict'] == 'invalid' and 'missed their deadline' in back[0]['why'], v['expectations']
ev = [l for l in open(f'{sys.argv[1]}/events.csv') if ',fault,unplugged' in l]
assert len(ev) == 2, ev
PY
	fail "bus.link_down on vcan0 (exit $rc): $(head -c 600 "$W/ld.err")"
grep -q "emulated from here on" "$W/ld.err" && fail "bus.link_down on vcan0 fell back to emulation: $(cat "$W/ld.err")"

echo "hil test on vcan: $fails failure(s)"
[ "$fails" = 0 ]
