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
	[ $n = manta_imu_frozen ] && want=1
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
echo "hil test on vcan: $fails failure(s)"
[ "$fails" = 0 ]
