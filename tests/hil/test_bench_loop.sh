#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# hil bench loop's output, not its figures (those are a benchmark's): at the
# config's rate and at --rate 10000 each figure is labelled with the rate it
# ran at, the rounds alternate, and --json is valid JSON with null where a
# figure is missing (no cyclictest), never a bare nan; hil bench calls the
# same way.
# usage: test_bench_loop.sh HIL SOURCE_ROOT
set -u
HIL=$(realpath "$1")
ROOT=$2
fails=0
cd "$ROOT"
for rate in "" 10000; do
	out=$("$HIL" bench loop --seconds 0.4 --rounds 2 --no-cyclictest --json --configs configs/manta.yaml \
		${rate:+--rate $rate} 2> /dev/null)
	python3 - "${rate:-1000}" "$out" <<'PY' || { echo "FAIL --json at ${rate:-its} rate: $out"; fails=$((fails + 1)); }
import json, sys
j = json.loads(sys.argv[2])
assert j['rate_hz'] == float(sys.argv[1]) and j['rounds'] == 2, j
assert j['ticks'] == round(0.4 * j['rate_hz']), j
assert j['cyclictest_p99_us'] is None and j['ratio_p99'] is None and j['wake_p99_us'] > 0, j
assert j['lockstep_0']['rtf'] > 1, j
hp = j['guest_halt_poll_ns']   # a KVM guest's halt polling, null elsewhere
assert hp is None or (isinstance(hp, int) and hp >= 0), j
PY
done
txt=$("$HIL" bench loop --seconds 0.4 --rounds 2 --no-cyclictest --rate 10000 --configs configs/manta.yaml 2>&1)
echo "$txt" | grep -q "at 10000 Hz, 2 alternating rounds" && echo "$txt" | grep -q "of the 100 us tick" ||
	{ echo "FAIL the text at 10 kHz: $txt"; fails=$((fails + 1)); }
"$HIL" bench loop --rate 5 > /dev/null 2>&1; [ $? = 2 ] || { echo "FAIL --rate 5 accepted"; fails=$((fails + 1)); }
# loop.wake_spin_us (--spin-us): asleep to 200 us before each 1 ms tick, then
# spinning: said in the JSON and the text, and the median tick starts within
# that margin (its sleep that late at the median would be no real-time host);
# a margin not under the tick refused, by the bench and by the config (its
# file, line and key)
out=$("$HIL" bench loop --seconds 0.4 --rounds 2 --no-cyclictest --json --configs configs/manta.yaml \
	--spin-us 200 2> /dev/null)
python3 - "$out" <<'PY' || { echo "FAIL --spin-us 200 --json: $out"; fails=$((fails + 1)); }
import json, sys
j = json.loads(sys.argv[1])
assert j['wake_spin_us'] == 200 and j['rate_hz'] == 1000 and j['ticks'] == 400, j
assert 0 <= j['wake_p50_us'] < 200 and j['board_polls'] is False, j
PY
# --board-polls: the stand-in board polls (said in the JSON), every sync still answered
out=$("$HIL" bench loop --seconds 0.4 --rounds 2 --no-cyclictest --json --configs configs/manta.yaml \
	--board-polls 2> /dev/null)
python3 - "$out" <<'PY' || { echo "FAIL --board-polls --json: $out"; fails=$((fails + 1)); }
import json, sys
j = json.loads(sys.argv[1])
assert j['board_polls'] is True and j['ticks'] == 400 and j['overruns'] < 400, j
PY
"$HIL" bench loop --seconds 0.4 --rounds 2 --no-cyclictest --configs configs/manta.yaml --spin-us 50 2>&1 |
	grep -q "sleeps to 50 us before each tick and spins the rest" || { echo "FAIL --spin-us text"; fails=$((fails + 1)); }
"$HIL" bench loop --rate 10000 --spin-us 100 > /dev/null 2>&1; [ $? = 2 ] ||
	{ echo "FAIL --spin-us 100 at 10 kHz accepted"; fails=$((fails + 1)); }
T=$(mktemp -d)
sed "s|^  lockstep_timeout_s:.*|&\n  wake_spin_us: 1000|; s|^  dbc: \([^ ]*\).*|  dbc: $PWD/configs/\1|" configs/manta.yaml > "$T/spin.yaml"
line=$(grep -n "wake_spin_us" "$T/spin.yaml" | cut -d: -f1)
msg=$("$HIL" run "$T/spin.yaml" --check 2>&1); rc=$?
[ $rc = 2 ] && echo "$msg" | grep -q "spin.yaml:$line:.*loop.wake_spin_us: 1000 is not less than the tick (1000 us at 1000 Hz)" ||
	{ echo "FAIL loop.wake_spin_us: 1000 at 1 kHz: exit $rc, $msg"; fails=$((fails + 1)); }
rm -rf "$T"
# hil bench calls: every figure there, finite and positive, in JSON and text,
# exit 0 (every frame sent was received: else it says so and exits 1); bad
# options refused with exit 2
out=$("$HIL" bench calls --n 200 --spin-us 20 --json 2> /dev/null) || { echo "FAIL bench calls exit $?"; fails=$((fails + 1)); }
python3 - "$out" <<'PY' || { echo "FAIL bench calls --json: $out"; fails=$((fails + 1)); }
import json, math, sys
j = json.loads(sys.argv[1])
assert j['bus'] == 'socket pair' and j['n'] == 200 and j['spin_us'] == 20, j
for k in ('recv_empty_us', 'poll0_us', 'send_recv_1_us', 'send_recv_3_us', 'send_recv_8_us',
          'round_trip_sleep_us', 'round_trip_spin_us'):
    assert math.isfinite(j[k]) and 0 < j[k] < 1e5, (k, j)
PY
txt=$("$HIL" bench calls --n 200 2>&1)
echo "$txt" | grep -q "round trip, polling first" && echo "$txt" | grep -q "up to 50 us on each side" ||
	{ echo "FAIL bench calls text: $txt"; fails=$((fails + 1)); }
for bad in "--n 5" "--spin-us -1" "--spin-us 2e5" "--bogus" "--n"; do
	"$HIL" bench calls $bad > /dev/null 2>&1; [ $? = 2 ] || { echo "FAIL bench calls $bad accepted"; fails=$((fails + 1)); }
done
echo "bench loop output: $fails failure(s)"
[ $fails = 0 ]
