#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# hil bench loop's output, not its figures (those are a benchmark's): at the
# config's rate and at --rate 10000 each figure is labelled with the rate it
# ran at, the rounds alternate, and --json is valid JSON with null where a
# figure is missing (no cyclictest), never a bare nan.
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
PY
done
txt=$("$HIL" bench loop --seconds 0.4 --rounds 2 --no-cyclictest --rate 10000 --configs configs/manta.yaml 2>&1)
echo "$txt" | grep -q "at 10000 Hz, 2 alternating rounds" && echo "$txt" | grep -q "of the 100 us tick" ||
	{ echo "FAIL the text at 10 kHz: $txt"; fails=$((fails + 1)); }
"$HIL" bench loop --rate 5 > /dev/null 2>&1; [ $? = 2 ] || { echo "FAIL --rate 5 accepted"; fails=$((fails + 1)); }
echo "bench loop output: $fails failure(s)"
[ $fails = 0 ]
