#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
#
# hil campaign, the ways a lab runs one (tests/faults/campaign/):
#   - plan: 20 numbered runs of c20.yaml, what each varies;
#   - run --jobs 2: every run a verdict, the report (JSON, table, JUnit, SVG)
#     with its per-kind summary;
#   - interrupted half way (SIGINT) and run again: it goes on from where it
#     stopped, and the report is the same, byte for byte;
#   - GNU parallel through the printed command line (local ':' sshlogin):
#     the same report;
#   - broken.yaml: a controller that crashes and one that hangs are reported
#     as not valid and timed out, and the campaign completes;
#   - a directory of another plan's runs is refused; bad campaign files, and a
#     matrix value the scenario cannot take, at their line and column, before
#     any run.
#
# usage: test_campaign.sh HIL SOURCE_ROOT
set -u
HIL=$1
ROOT=$2
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
fails=0
pass() { echo "ok   $*"; }
fail() { echo "FAIL $*"; fails=$((fails + 1)); }
C=$ROOT/tests/faults/campaign

n=$("$HIL" campaign plan "$C/c20.yaml" | head -1 | grep -o '[0-9]* runs' | cut -d' ' -f1)
[ "$n" = 20 ] && pass "plan: 20 runs" || fail "plan: '$n' runs, want 20"
# a value given as a map brings its own settings
printf 'campaign:\n  scenario: %s/base.yaml\nmatrix:\n  kind: [bus.drop, {kind: bus.delay, params.delay_s: 0.15}]\n' "$C" > "$W/map.yaml"
"$HIL" campaign plan "$W/map.yaml" > "$W/map.txt" 2>&1
grep -q "run 0: .*kind=bus.drop --set expect" "$W/map.txt" &&
	grep -q "run 1: .*faults.enc_lost.kind=bus.delay --set faults.enc_lost.params.delay_s=0.15 " "$W/map.txt" &&
	pass "a matrix value given as a map: its settings with it, in its run only" || fail "map values: $(cat "$W/map.txt")"

"$HIL" campaign run "$C/c20.yaml" --jobs 2 --out "$W/a" > "$W/a.txt" 2>&1
rc=$?
python3 - "$W/a" <<'PY' && [ $rc = 0 ] && pass "run --jobs 2: 20 verdicts, the report and its summary" ||
import json, sys, xml.etree.ElementTree as ET
d = sys.argv[1]
r = json.load(open(f'{d}/report.json'))
assert r['runs'] == 20 and len(r['rows']) == 20 and r['counts']['pass'] == 20, r['counts']
kinds = {s['kind']: s for s in r['summary']}
assert set(kinds) == {'bus.drop', 'bus.freeze'}, kinds
for s in kinds.values():
    assert s['runs'] == 10 and s['judged'] == 10 and s['detected'] == 10 and s['detection_rate'] == 1, s
    assert 0.05 < s['latency_p50_s'] <= s['latency_p95_s'] <= s['latency_max_s'] <= 0.2, s
row = r['rows'][7]   # mixed radix, the last key fastest: kind 0, message 1, at_s 2
assert row['values'] == {'kind': 'bus.drop', 'message': 'Encoder_R2', 'at_s': '1'}, row
assert row['detected'] is True and row['status'] == 'pass', row
v = json.load(open(f'{d}/runs/7/verdict.json'))
f = v['faults'][0]
assert f['kind'] == 'bus.drop' and f['matched'] == 100 and f['dropped'] == 100, f   # 0.5 s at 200 Hz
j = ET.parse(f'{d}/junit.xml').getroot()
assert len(j.findall('.//testcase')) == 20 and not j.findall('.//failure'), ET.tostring(j)[:300]
for svg in ('latency.svg', 'matrix.svg'):
    ET.parse(f'{d}/{svg}')
PY
	fail "run --jobs 2 (exit $rc): $(tail -5 "$W/a.txt")"

# interrupted, then resumed
"$HIL" campaign run "$C/c20.yaml" --jobs 1 --out "$W/b" > "$W/b1.txt" 2>&1 &
pid=$!
for _ in $(seq 1 600); do
	[ "$(ls "$W"/b/runs/*/result.json 2> /dev/null | wc -l)" -ge 8 ] && break
	sleep 0.05
done
kill -INT $pid
wait $pid
rc1=$?
done1=$(ls "$W"/b/runs/*/result.json 2> /dev/null | wc -l)
"$HIL" campaign run "$C/c20.yaml" --jobs 2 --out "$W/b" > "$W/b2.txt" 2>&1
rc2=$?
if [ $rc1 = 1 ] && [ "$done1" -ge 8 ] && [ "$done1" -lt 20 ] && [ $rc2 = 0 ] &&
	grep -q "$((20 - done1)) of runs 0-19 to run ($done1 done before)" "$W/b2.txt" &&
	cmp -s "$W/a/report.json" "$W/b/report.json"; then
	pass "interrupted after $done1 runs (exit $rc1), resumed: the rest run, the same report"
else
	fail "interrupt and resume: exit $rc1 after $done1 runs, then $rc2; $(tail -3 "$W/b2.txt"); $(diff "$W/a/report.json" "$W/b/report.json" | head -5)"
fi

# GNU parallel, through the command line the campaign prints
if command -v parallel > /dev/null; then
	"$HIL" campaign parallel "$C/c20.yaml" --jobs 2 --out "$W/c" > "$W/c.sh" 2> /dev/null
	bash "$W/c.sh" > "$W/c.txt" 2>&1
	rc=$?
	if [ $rc = 0 ] && grep -q "sshlogin ':'" "$W/c.sh" && cmp -s "$W/a/report.json" "$W/c/report.json"; then
		pass "GNU parallel (sshlogin ':'): the same report as --jobs 2"
	else
		fail "GNU parallel (exit $rc): $(cat "$W/c.sh"; tail -5 "$W/c.txt")"
	fi
else
	fail "GNU parallel is not installed (apt-get install parallel)"
fi

# a crashing and a hanging controller
"$HIL" campaign run "$C/broken.yaml" --jobs 3 --out "$W/x" > "$W/x.txt" 2>&1
rc=$?
python3 - "$W/x" <<'PY' && [ $rc = 1 ] && pass "a crashed controller: not valid; a hung one: timed out; the campaign completes" ||
import json, sys
r = json.load(open(f'{sys.argv[1]}/report.json'))
st = [row['status'] for row in r['rows']]
assert st == ['pass', 'invalid', 'timeout'], st
assert 'signal 11' in r['rows'][1]['why'], r['rows'][1]
res = json.load(open(f'{sys.argv[1]}/runs/2/result.json'))
assert res['status'] == 'timeout' and 5.5 < res['wall_s'] < 30, res
PY
	fail "broken controllers (exit $rc): $(tail -6 "$W/x.txt")"

# a directory that holds another plan's runs is not resumed with this one
sed "s#scenario: base.yaml#scenario: $C/base.yaml#; s/step: 0.2/step: 0.4/" "$C/c20.yaml" > "$W/other.yaml"
"$HIL" campaign run "$W/other.yaml" --out "$W/a" > "$W/other.txt" 2>&1
rc=$?
[ $rc = 2 ] && grep -q "holds the runs of another plan" "$W/other.txt" &&
	pass "another plan's directory refused (exit 2)" || fail "another plan over a campaign's runs: exit $rc $(cat "$W/other.txt")"

# bad campaign files: the file, line and column
printf 'campaign:\n  scenario: %s/base.yaml\n  fault: nope\n' "$C" > "$W/bad2.yaml"
printf 'campaign:\n  scenario: %s/base.yaml\nmatrix:\n  at_s: {from: 3, to: 1}\n' "$C" > "$W/bad3.yaml"
printf 'campaign:\n  scenario: %s/base.yaml\nmatrix:\n  message: [Encoder_L1]\n  kind: [bus.drop, bus.nope]\n' "$C" > "$W/bad4.yaml"
"$HIL" campaign plan "$W/bad2.yaml" > /dev/null 2> "$W/bad2.txt"; r2=$?
"$HIL" campaign plan "$W/bad3.yaml" > /dev/null 2> "$W/bad3.txt"; r3=$?
"$HIL" campaign run "$W/bad4.yaml" --out "$W/bad4" > /dev/null 2> "$W/bad4.txt"; r4=$?
if [ $r2 = 2 ] && grep -q "bad2.yaml:3:10: error: campaign.fault: .*no fault named 'nope'" "$W/bad2.txt" &&
	[ $r3 = 2 ] && grep -q "bad3.yaml:4:9: error: matrix.at_s: from 3 does not reach to 1" "$W/bad3.txt" &&
	[ $r4 = 2 ] && grep -q "bad4.yaml:5:3: error: matrix.kind: bus.nope: .*no fault kind 'bus.nope'" "$W/bad4.txt" &&
	[ ! -e "$W/bad4/runs" ]; then
	pass "bad campaign files refused at their line and column"
else
	fail "bad campaign files: $r2 $(cat "$W/bad2.txt"); $r3 $(cat "$W/bad3.txt"); $r4 $(cat "$W/bad4.txt")"
fi

echo "hil campaign: $fails failure(s)"
[ "$fails" = 0 ]
