#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
#
# The CAN layer against can-utils on a real SocketCAN bus (vcan0, made by
# tools/vcan-sandbox): frames from cansend/cangen received with kernel time
# stamps and decoded; frames the project sends captured by candump and
# decoding to the values sent; a log the project wrote replayed by canplayer
# and captured identically; a candump -L log read by the project; error
# frames turned into bus states; the link going down, up, and the interface
# being re-created.
#
# usage: test_vcan_interop.sh HIL_EXECUTABLE SOURCE_ROOT
set -u
HIL=$1
ROOT=$2
MANTA=$ROOT/configs/manta.dbc
W=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null; rm -rf "$W"' EXIT
fails=0
pass() { echo "ok   $*"; }
fail() { echo "FAIL $*"; fails=$((fails + 1)); }
# Wait until a background capture has bound its socket (it shows in /proc/net/can/raw
# only on some kernels, so give it a moment and a first frame to prove it).
# settle N: the listeners started in the background are up: N raw sockets
# bound on the bus (one each, told apart by the socket the kernel's receive
# lists name).  A fixed sleep (1 s) was too short on a loaded machine.
rcv_socks() { cat /proc/net/can/rcvlist_* 2>/dev/null | awk '$NF == "raw" && !($5 in u) { u[$5]; n++ } END { print n + 0 }'; }
settle() {
	local i
	for i in $(seq 200); do
		[ "$(rcv_socks)" -ge "$1" ] && return 0
		sleep 0.05
	done
	echo "note: $(rcv_socks) of $1 listeners up after 10 s"
}

for t in candump cansend cangen canplayer; do
	command -v $t >/dev/null || { echo "FAIL can-utils missing: $t"; exit 1; }
done

# FD frames need the CAN FD MTU on the bus.
ip link set vcan0 down && ip link set vcan0 mtu 72 && ip link set vcan0 up

# 1. cangen -> hil can dump and candump side by side: the same lines, time stamps included
"$HIL" can dump vcan0 --count 300 > "$W/hil.log" &
candump -r 8388608 -L -n 300 vcan0 > "$W/cd.log" &
settle 2
cangen vcan0 -n 300 -g 1 -m
wait
if [ "$(wc -l < "$W/hil.log")" = 300 ] && cmp -s "$W/hil.log" "$W/cd.log"; then
	pass "cangen: 300 frames received by hil can dump, identical to candump -L (stamps too)"
else
	fail "cangen: hil can dump and candump differ"; diff "$W/hil.log" "$W/cd.log" | head -5
fi
if awk -F'[()]' '{ if ($2 + 0 <= 0 || $2 < prev) bad = 1; prev = $2 } END { exit bad }' "$W/hil.log"; then
	pass "kernel receive time stamps present and monotonic"
else
	fail "time stamps missing or going backwards"
fi

# 2. cansend a frame built by hil dbc encode -> received -> decoded to the value sent
frame=$("$HIL" dbc encode "$MANTA" MotorCmd_R2 R2_VoltageCmd=-7.25 R2_Mode=VOLTAGE R2_Alive=9 R2_Tick=123456)
"$HIL" can dump vcan0 --count 1 > "$W/one.log" &
settle 1
cansend vcan0 "$frame"
wait
dec=$("$HIL" dbc decode "$MANTA" "$W/one.log" --json)
if echo "$dec" | grep -q '"R2_VoltageCmd":-7.25' && echo "$dec" | grep -q '"R2_Tick":123456' &&
   echo "$dec" | grep -q '"R2_Mode":"VOLTAGE"'; then
	pass "cansend $frame received and decoded to R2_VoltageCmd=-7.25 V, Tick 123456"
else
	fail "cansend frame decoded as: $dec"
fi

# 3. frames the project sends, captured by candump, decode to the values sent
candump -r 8388608 -L -n 4 vcan0 > "$W/cap.log" &
settle 1
"$HIL" dbc encode "$MANTA" Imu_Gyro Imu_P=-500.5 Imu_Q=0.02 Imu_R=655.34 Imu_GyroAlive=1 --iface vcan0 >/dev/null
"$HIL" dbc encode "$MANTA" Depth Depth_Pressure=112345 Depth_Depth=1.2345 Depth_WaterTemp=21.5 Depth_Alive=2 --iface vcan0 >/dev/null
"$HIL" can send vcan0 18FF0102#0102 123##1AABBCC
wait
dec=$("$HIL" dbc decode "$MANTA" "$W/cap.log" --json 2>/dev/null)
if echo "$dec" | grep -q '"Imu_P":-500.5' && echo "$dec" | grep -q '"Imu_R":655.34' &&
   echo "$dec" | grep -Eq '"Depth_Depth":1\.234(5|4999)' &&
   grep -q ' 18FF0102#0102$' "$W/cap.log" && grep -Eq ' 123##[15]AABBCC$' "$W/cap.log"; then
	pass "hil's own frames captured by candump and decoded to the values sent (extended and FD too)"
else
	fail "frames sent by hil: candump saw:"; cat "$W/cap.log"; echo "$dec"
fi

# 4. a log the project wrote, replayed by canplayer, captured identically
{
	echo "(100.000000) vcan0 010#1203000000000000"
	echo "(100.001000) vcan0 1ABCDEF0#DEADBEEF"
	echo "(100.002000) vcan0 321#R"
	echo "(100.003000) vcan0 321#R5"
	echo "(100.004000) vcan0 456##300112233445566778899AABB"
	echo "(100.005000) vcan0 7FF#"
	for i in $(seq 1 50); do printf '(100.%06d) vcan0 %03X#%02X%02X\n' $((10000 + i * 100)) $((0x600 + i)) $i $((i * 3 % 256)); done
} > "$W/proj.log"
# the project must itself read and write this log unchanged
"$HIL" dbc decode "$MANTA" "$W/proj.log" > /dev/null || fail "hil could not read its own log"
n=$(wc -l < "$W/proj.log")
candump -r 8388608 -L -n "$n" vcan0 > "$W/replayed.log" &
settle 1
canplayer -I "$W/proj.log"
wait
# kernels since 6.x add the FD-format flag (4) to the flags nibble of FD frames
nofdf() { cut -d' ' -f2- "$1" | sed -E 's/##4/##0/; s/##5/##1/; s/##6/##2/; s/##7/##3/'; }
if diff <(nofdf "$W/proj.log") <(nofdf "$W/replayed.log") > "$W/d"; then
	pass "canplayer replayed the project's log ($n frames: classic, extended, remote, FD) and candump captured it identically"
else
	fail "canplayer replay differs:"; head -5 "$W/d"
fi

# 5. a candump -L log read by the project: decoded, and replayed by hil can play identically
candump -r 8388608 -L -n "$n" vcan0 > "$W/again.log" &
settle 1
"$HIL" can play vcan0 "$W/replayed.log" --timing
wait
if diff <(cut -d' ' -f2- "$W/replayed.log") <(cut -d' ' -f2- "$W/again.log") > "$W/d"; then
	pass "hil can play replayed a candump -L log; candump captured it identically"
else
	fail "hil can play differs:"; head -5 "$W/d"
fi
gaps=$(awk -F'[()]' 'NR > 1 { printf "%.0f\n", ($2 - prev) * 1e6 } { prev = $2 }' "$W/again.log" | sed -n 7,56p | sort -n | sed -n '25p')
# What --timing must do is never send ahead of the log's schedule: the median
# gap is at least 70 us of the log's 100 (the same log played without
# --timing in the sandbox: 39 us).  How late a frame goes out is the
# machine's (under UBSan in the sandbox the median was 478 us): the upper
# bound only catches a unit slip (a gap slept in ms, 100000 us).
if [ -n "$gaps" ] && [ "$gaps" -ge 70 ] && [ "$gaps" -le 5000 ]; then
	pass "--timing kept the log's 100 us gaps (median seen $gaps us)"
else
	fail "--timing: median gap ${gaps:-none} us, want about 100"
fi

# 6. error frames: error-passive and bus-off visible to the caller
"$HIL" can dump vcan0 --count 3 --stats > "$W/err.log" 2> "$W/err.txt" &
settle 1
cansend vcan0 20000004#0010000000000000
cansend vcan0 20000040#0000000000000000
cansend vcan0 123#11
wait
if grep -q 'error-active -> error-passive' "$W/err.txt" && grep -q 'error-passive -> bus-off' "$W/err.txt" &&
   grep -q 'error frames 2' "$W/err.txt"; then
	pass "error frames reported: error-passive, then bus-off, counted"
else
	fail "error frames:"; cat "$W/err.txt"
fi

# 8. id filters, and live decoding from the interface
"$HIL" can dump vcan0 --filter 120:7F0 --filter 18FF0000:1FFF0000 --count 3 --timeout 3 > "$W/flt.log" &
"$HIL" dbc decode "$MANTA" --iface vcan0 --count 2 --json > "$W/live.jsonl" &
settle 2
cansend vcan0 "$frame"
cansend vcan0 123#0011223344556677
cansend vcan0 18FF0102#01
cansend vcan0 130#00
cansend vcan0 18FE0102#02
cansend vcan0 12A#03
wait
if [ "$(cut -d' ' -f3 "$W/flt.log" | tr '\n' ' ')" = "123#0011223344556677 18FF0102#01 12A#03 " ] &&
   grep -q '"R2_VoltageCmd":-7.25' "$W/live.jsonl" && grep -q '"message":"ServoCmd_B2"' "$W/live.jsonl"; then
	pass "id filters (standard and extended) pass exactly the matching frames; live decode on vcan0"
else
	fail "filters or live decode:"; cat "$W/flt.log" "$W/live.jsonl"
fi

# 7. link down and up, and the interface removed and re-created: seen and recovered
"$HIL" can dump vcan0 --count 2 > "$W/link.log" 2> "$W/link.txt" &
settle 1
cansend vcan0 111#01
sleep 0.2
ip link set vcan0 down; sleep 0.5; ip link set vcan0 up; sleep 0.5
ip link del vcan0; sleep 0.3; ip link add dev vcan0 type vcan; ip link set vcan0 mtu 72 up; sleep 0.6
cansend vcan0 222#02
wait
if grep -q 'link down' "$W/link.txt" && grep -q 'link up' "$W/link.txt" && grep -q '222#02' "$W/link.log"; then
	pass "link down/up and re-created interface detected; frames received after recovery"
else
	fail "link recovery:"; cat "$W/link.txt" "$W/link.log"
fi

echo "vcan interop: $fails failure(s)"
[ "$fails" = 0 ]
