#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
#
# hil test as a bench engineer meets it, on a socket pair with the reference
# boards (no CAN needed: it runs under ASan on the host too):
#   - every scenario of configs/scenarios runs to its verdict: all pass but
#     manta_depth_drift, which fails by design (exit 1, the expectations named);
#     JUnit XML parses and counts the same;
#   - frames are accounted for in every scenario: received = applied +
#     rejected + dropped by a fault - added by a fault + after the end +
#     overflowed; every bus fault's own count is exact where the schedule
#     fixes it (300 encoder frames in 1.5 s at 200 Hz);
#   - every trigger kind activates where it must (events.csv, and on DDS
#     with --dds), and the
#     seeded random time is the same twice;
#   - each expectation kind holds and fails (tests/faults/kinds.yaml);
#   - a faulted lockstep run gives identical recordings twice, and --replay
#     of it the same state.csv bit for bit;
#   - each bad scenario of tests/faults/bad is refused with exit 2 at its
#     line and column.
#
# usage: test_scenarios.sh HIL SOURCE_ROOT
set -u
HIL=$1
ROOT=$2
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
fails=0
pass() { echo "ok   $*"; }
fail() { echo "FAIL $*"; fails=$((fails + 1)); }
SC=$ROOT/configs/scenarios

n_sc=$(ls "$SC"/*.yaml | wc -l)
[ "$n_sc" -ge 12 ] && pass "$n_sc example scenarios" || fail "only $n_sc example scenarios"

# every example: its verdict, JSON and accounting
for f in "$SC"/*.yaml; do
	name=$(basename "$f" .yaml)
	"$HIL" test "$f" --out "$W/$name" --junit "$W/$name.xml" --quiet > /dev/null 2> "$W/$name.err"
	rc=$?
	want=0
	[ "$name" = manta_depth_drift ] && want=1
	# a realtime example on a machine too busy to keep its deadlines says so
	# (verdict "invalid", its expectations not passed): not this test's failure
	if [ $rc = 1 ] && [ $want = 0 ] && grep -q '"verdict": "invalid"' "$W/$name/verdict.json" 2> /dev/null; then
		pass "$name: not valid here (the machine missed its deadlines), as its verdict says"
		continue
	fi
	if [ $rc -ne $want ]; then
		fail "$name: exit $rc, want $want: $(head -c 400 "$W/$name.err")"
		continue
	fi
	python3 - "$W/$name/verdict.json" "$W/$name.xml" "$want" <<'PY' || fail "$name: verdict.json / JUnit"
import json, sys, xml.etree.ElementTree as ET
v = json.load(open(sys.argv[1]))
want_fail = sys.argv[3] == '1'
fr = v['frames']
lhs = fr['rx']
rhs = fr['applied'] + fr['rejected'] + fr['rx_fault_dropped'] - fr['rx_fault_added'] + fr['after_end'] + fr['overflow']
assert lhs == rhs, f"frames received {lhs} != accounted {rhs}: {fr}"
for x in v['faults']:
    if x['kind'].startswith('bus.') and x['kind'] not in ('bus.babble', 'bus.inject'):
        assert x['dropped'] + x['delayed'] <= x['matched'], x
        assert x['released'] <= x['delayed'] + x['duplicated'], x
failed = [e['name'] for e in v['expectations'] if not e['ok']]
assert bool(failed) == want_fail, f"failed: {failed}"
assert v['verdict'] == ('fail' if want_fail else 'pass'), v['verdict']
suites = ET.parse(sys.argv[2]).getroot().findall('testsuite')
assert len(suites) == 1
cases = suites[0].findall('testcase')
assert len(cases) == len(v['expectations']) + 1, len(cases)
assert sum(1 for c in cases if c.find('failure') is not None) == len(failed)
assert int(suites[0].get('failures')) == len(failed)
PY
	pass "$name: exit $rc, verdict, frames accounted, JUnit"
done
"$HIL" test "$SC/manta_depth_drift.yaml" --out "$W/frozen_table" > "$W/frozen.txt" 2>&1
grep -q "FAIL.*not by t = 5.000 s" "$W/frozen.txt" &&
	pass "the failing scenario names its expectation and when it failed" ||
	fail "failing scenario table: $(cat "$W/frozen.txt")"

# exact fault counts and activation ticks
python3 - "$W" <<'PY' && pass "fault counts exact, activations on their ticks" || fail "fault counts / activations"
import json, sys, csv
w = sys.argv[1]
def faults(n):
    return {x['name']: x for x in json.load(open(f'{w}/{n}/verdict.json'))['faults']}
def events(n):
    return [(int(r[1]), r[3]) for r in csv.reader(open(f'{w}/{n}/events.csv')) if r[2] == 'fault']
f = faults('manta_encoder_lost')['enc_lost']
assert f['dropped'] == 300 and f['matched'] == 300, f        # 1.5 s of a 5 ms frame
assert events('manta_encoder_lost') == [(2000, 'enc_lost on'), (3500, 'enc_lost off')], events('manta_encoder_lost')
f = faults('fish_encoder_lost')['enc_lost']
assert f['dropped'] == 200, f                                # after_frames: 1 s of a 5 ms frame
ev = events('fish_encoder_lost')
assert len(ev) == 2 and ev[1][0] - ev[0][0] == 1000, ev
ev = events('manta_supply_sag')
assert [t for t, w_ in ev if w_ == 'sag_l1 on'] == [1000, 3500], ev   # repeat every 2.5 s
assert [t for t, w_ in ev if w_ == 'sag_l1 off'] == [3000, 5500], ev
m = json.load(open(f'{w}/manta_supply_sag/manifest.json'))['scenario']
assert [(a['tick'], a['what']) for a in m['activations']] == ev and m['faults'] == 2, m   # the manifest too
ev = events('fish_wheel_open')
assert len(ev) == 2 and 1000 <= ev[0][0] <= 3000 and ev[1][0] - ev[0][0] == 500, ev   # random_at_s [1, 3]
ev = events('manta_servo_jam')
assert len(ev) == 1 and ev[0][1] == 'jam on', ev               # when: once, to the end
st = list(csv.reader(open(f'{w}/manta_servo_jam/state.csv')))
col = st[0].index(next(h for h in st[0] if h.startswith('depth ')))
first = next(int(round(float(r[0]) * 1000)) for r in st[1:] if float(r[col]) > 0.05)
assert abs(first - ev[0][0]) <= 10, (first, ev)                 # state.csv at 100 Hz
f = faults('fish_command_delay')['slow_bus']
assert f['delayed'] > 700 and f['released'] >= f['delayed'] - 10, f
f = faults('fish_babble')
assert f['flood']['added'] == 4000 and f['errors']['added'] == 20, f
f = faults('manta_bus_250k')['slow_bus']
assert f['matched'] == f['released'] + f['queue_full'] + f['waiting_at_end'] and f['queue_full'] > 0, f
assert f['bus_bits'] > 0.99 * 250000 * 2.5, f                   # a full bus from 0.5 s to 3 s
f = faults('manta_leak')
assert f['leak']['ticks_active'] == 7000 and f['net']['ticks_active'] == 2000, f
st = list(csv.reader(open(f'{w}/manta_leak/state.csv')))
col = st[0].index(next(h for h in st[0] if h.startswith('depth ')))
d3, d8 = float(st[301][col]), float(st[-1][col])
assert d8 > d3 + 0.1, (d3, d8)                                  # it sinks as it leaks
v = json.load(open(f'{w}/manta_command_corrupt/verdict.json'))
assert faults('manta_command_corrupt')['bad_dlc']['corrupted'] == 200 and v['frames']['rejected'] == 200, v
PY

# the faults whose effect is a number, against the same run without them
"$HIL" test "$ROOT/tests/faults/effects2.yaml" --out "$W/e2" --quiet > /dev/null 2>&1
rc=$?
"$HIL" test "$ROOT/tests/faults/effects2_none.yaml" --out "$W/e2n" --quiet > /dev/null 2>&1
rc=$((rc + $?))
"$HIL" dbc decode "$ROOT/configs/manta.dbc" "$W/e2/can.log" --json 2> /dev/null | grep '"Encoder_R1"' > "$W/e2.enc"
python3 - "$W" <<'PY' && [ $rc = 0 ] && pass "servo_slow, backlash, ramp and miscount: each its exact effect" ||
import csv, json, sys
w = sys.argv[1]
def state(d):
    r = list(csv.reader(open(f'{w}/{d}/state.csv')))
    rows = [[float(x) for x in row] for row in r[1:]]
    return rows, lambda name: r[0].index(next(x for x in r[0] if x.startswith(name + ' ')))
a, ca = state('e2')
b, cb = state('e2n')
def maxrate(rows, c, t0, t1):
    return max(abs(q[c] - p[c]) / (q[0] - p[0]) for p, q in zip(rows, rows[1:]) if t0 <= p[0] and q[0] <= t1)
def p2p(rows, c, t0, t1):
    v = [r[c] for r in rows if t0 <= r[0] <= t1]
    return max(v) - min(v)
# slow: P1 no faster than 0.5 rad/s while it is on (it swings at 1.7 without)
rf, rn = maxrate(a, ca('servo_pos.P1'), 1.1, 3.0), maxrate(b, cb('servo_pos.P1'), 1.1, 3.0)
assert rf <= 0.5 * 1.03 and rn > 1.5, (rf, rn)
# lash: P2's swing smaller by the 0.1 rad of play
pf, pn = p2p(a, ca('servo_pos.P2'), 1.5, 3.0), p2p(b, cb('servo_pos.P2'), 1.5, 3.0)
assert abs(pn - pf - 0.1) < 0.005, (pf, pn)
# ramp: 1000 ticks at 0.5 a second from 1: 1.5 exactly
f = {x['name']: x for x in json.load(open(f'{w}/e2/verdict.json'))['faults']}
assert f['ramp']['param_before'] == 1 and abs(f['ramp']['param_last'] - 1.5) < 1e-12, f['ramp']
# miscount: the counts sent for 1 s are 3/4 of the motor's; when it ends the
# reading jumps by the quarter it missed (a third of what it sent meanwhile)
p = [json.loads(l)['signals']['R1_Position'] for l in open(f'{w}/e2.enc')]
d = [q - r for r, q in zip(p, p[1:])]
j = max(range(len(d)), key=lambda i: d[i])
sent = sum(d[j - 200:j])                 # 1000 ticks: 200 encoder frames at 200 Hz
missed = d[j] - (d[j - 1] + d[j + 1]) / 2
assert abs(missed - sent / 3) < 0.02 * sent / 3, (missed, sent, j)
assert f['miscount']['ticks_active'] == 1000 and f['slow']['ticks_active'] == 2000, f
PY
	fail "the numeric faults' effects (exit $rc)"

# bus.reorder: the depth frames' alive counters in can.log swapped in pairs
"$HIL" test "$ROOT/tests/faults/reorder.yaml" --out "$W/reorder" --quiet > /dev/null 2>&1
rc=$?
python3 - "$W/reorder" <<'PY' && [ $rc = 0 ] && pass "bus.reorder: frames overtake each other in pairs, every one accounted" ||
import json, sys
d = sys.argv[1]
al = [int(l.split('#')[1][12], 16) for l in open(f'{d}/can.log') if l.split()[2].startswith('150#')]
steps = [(b - a) % 16 for a, b in zip(al, al[1:])]
back = sum(1 for x in steps if x >= 14)
f = json.load(open(f'{d}/verdict.json'))['faults'][0]
assert f['matched'] == 25 and f['overtook'] == 12 and f['delayed'] == 13 and f['released'] == 13, f
assert back == 13, (back, al)              # each held frame comes after one (the last, after two)
assert all(x in (1, 2, 3, 14, 15) for x in steps), steps   # nothing lost, nothing doubled
assert len(al) == 100, len(al)
PY
	fail "bus.reorder (exit $rc)"

# on_event: a fault started by the bridge's own events (stale, reject)
"$HIL" test "$ROOT/tests/faults/events.yaml" --out "$W/events" --quiet > /dev/null 2>&1
rc=$?
python3 - "$W/events/events.csv" <<'PY' && [ $rc = 0 ] && pass "on_event: faults start the tick after a stale and a reject event" ||
import csv, sys
ev = [(int(r[1]), r[2], r[3]) for r in list(csv.reader(open(sys.argv[1])))[1:]]
def first(kind, what):
    return next(t for t, k, w in ev if k == kind and w == what)
st = first('stale', 'MotorCmd_L1')
assert 1040 <= st <= 1060 and first('fault', 'on_stale on') == st + 1, ev
rj = first('reject', 'wrong_dlc')
assert rj == 2000 and first('fault', 'on_reject on') == rj + 1, ev
PY
	fail "on_event triggers (exit $rc): $(grep -v ',overrun,' "$W/events/events.csv" | head -20)"

# each sensor fault's exact effect, on ports the board's law does not read (the
# plant runs as without the faults until the actuator faults at 1.5 s), a
# dropout and a duplicate counted frame by frame
"$HIL" test "$ROOT/tests/faults/effects.yaml" --out "$W/eff" --quiet > /dev/null 2>&1
rc=$?
"$HIL" test "$ROOT/tests/faults/effects_none.yaml" --out "$W/eff0" --quiet > /dev/null 2>&1
python3 - "$W/eff" "$W/eff0" <<'PY' && [ $rc = 0 ] && pass "every sensor fault's effect exact, the plant untouched; dropout and duplicate counted; short and encoder loss seen" ||
import csv, json, math, statistics, sys
a = list(csv.reader(open(sys.argv[1] + '/state.csv')))
b = list(csv.reader(open(sys.argv[2] + '/state.csv')))
h = [x.split(' ')[0] for x in a[0]]
col = {n: h.index(n) for n in ('imu_f.x', 'imu_f.y', 'imu_f.z', 'imu_w.x', 'imu_w.y', 'imu_w.z', 'att.roll')}
rows = [r for r in range(1, len(a)) if float(a[r][0]) < 1.5]
changed = {h[i] for i in range(len(h)) if any(a[r][i] != b[r][i] for r in rows)}
assert changed == set(col), changed                    # nothing else moved before 1.5 s
win = [r for r in rows if 500 <= round(float(a[r][0]) * 1000) < 1000]
out = [r for r in rows if not 500 <= round(float(a[r][0]) * 1000) < 1000]
assert len(win) == 50 and all(a[r][col[c]] == b[r][col[c]] for r in out for c in col), 'outside the window'
v = lambda t, r, c: float(t[r][col[c]])
held = v(b, win[0], 'imu_f.x')
for r in win:
    k = round(float(a[r][0]) * 1000)
    assert v(a, r, 'imu_f.x') == held, ('stuck', r)
    assert v(a, r, 'imu_f.y') == v(b, r, 'imu_f.y') + 0.25, ('bias', r)
    assert abs(v(a, r, 'imu_f.z') - (v(b, r, 'imu_f.z') + 2 * (k - 500) * 1e-3)) < 1e-12, ('drift', r)
    assert abs(v(a, r, 'imu_w.x') - 3 * v(b, r, 'imu_w.x')) <= 1e-15 * abs(v(b, r, 'imu_w.x')), ('scale', r)
    assert abs(v(a, r, 'att.roll') - 0.01 * round(v(b, r, 'att.roll') / 0.01)) < 1e-15, ('quantize', r)
    assert math.isnan(v(a, r, 'imu_w.z')) == (k < 550), ('nan', r)   # for 50 ms
sd = statistics.pstdev(v(a, r, 'imu_w.y') - v(b, r, 'imu_w.y') for r in win)
assert 0.06 < sd < 0.15, ('noise sd', sd)
def ids(d):
    n = {}
    for l in open(d + '/can.log'):
        i = l.split()[2].split('#')[0]
        n[i] = n.get(i, 0) + 1
    return n
f = {x['name']: x for x in json.load(open(sys.argv[1] + '/verdict.json'))['faults']}
na, nb = ids(sys.argv[1]), ids(sys.argv[2])
assert f['gone']['dropped'] == 5 and na['142'] == nb['142'] - 5, (f['gone'], na['142'], nb['142'])
assert f['twice']['duplicated'] == f['twice']['released'] > 0 and na['160'] == nb['160'] + f['twice']['duplicated'], f['twice']
# NaN on imu_w.z: its frame (Imu_Gyro, 10 ms) not encoded for 50 ms (the
# board watches the IMU: a longer gap would be lost feedback, and SAFE)
assert json.load(open(sys.argv[1] + '/verdict.json'))['frames']['tx_encode_errors'] == 5 and na['141'] == nb['141'] - 5
PY
	fail "sensor fault effects (exit $rc)"

# the seeded random time: the same in a second run
"$HIL" test "$SC/fish_wheel_open.yaml" --out "$W/wheel2" --quiet > /dev/null 2>&1
cmp -s <(grep fault "$W/fish_wheel_open/events.csv") <(grep fault "$W/wheel2/events.csv") &&
	pass "random_at_s: the same activation twice" || fail "random_at_s differs between runs"

# a faulted lockstep run twice: the same recording (frames without their
# wall-clock stamps)
"$HIL" test "$SC/fish_command_delay.yaml" --out "$W/delay2" --quiet > /dev/null 2>&1
same=1
for k in applied.csv state.csv events.csv; do
	cmp -s "$W/fish_command_delay/$k" "$W/delay2/$k" || same=0
done
cmp -s <(cut -d' ' -f2- "$W/fish_command_delay/can.log") <(cut -d' ' -f2- "$W/delay2/can.log") || same=0
[ $same = 1 ] && pass "faulted lockstep run twice: identical recordings" || fail "faulted runs differ"

# --replay: the recording judged again, its state bit for bit (sensor,
# actuator and bus faults, triggers on time, ports and predicates); a trigger
# on frames the bridge sent cannot be replayed, and says so
for n in manta_depth_bias manta_supply_sag fish_command_delay fish_gyro_noisy manta_servo_jam manta_leak fish_tail_stuck manta_bus_250k; do
	"$HIL" test "$SC/$n.yaml" --replay "$W/$n" --out "$W/$n-replay" --quiet > /dev/null 2> "$W/$n-replay.err"
	rc=$?
	if [ $rc = 0 ] && cmp -s "$W/$n/state.csv" "$W/$n-replay/state.csv" &&
		cmp -s <(grep ,fault, "$W/$n/events.csv") <(grep ,fault, "$W/$n-replay/events.csv"); then
		pass "$n: --replay gives its state.csv bit for bit and passes again"
	else
		fail "$n: --replay exit $rc, state or activations differ: $(cat "$W/$n-replay.err")"
	fi
done
"$HIL" test "$SC/fish_encoder_lost.yaml" --replay "$W/fish_encoder_lost" --out "$W/fel-replay" > "$W/fel.txt" 2>&1
[ $? = 1 ] && grep -q "activations differ" "$W/fel.txt" && pass "a trigger on sent frames: the replay says it cannot judge" ||
	fail "fish_encoder_lost replay: $(cat "$W/fel.txt")"

# each expectation kind holding and failing
"$HIL" test "$ROOT/tests/faults/kinds.yaml" --out "$W/kinds" --quiet > /dev/null 2>&1
rc=$?
python3 - "$W/kinds/verdict.json" <<'PY' && [ $rc = 1 ] && pass "every expectation kind holds and fails as it must" ||
import json, sys
v = {e['name']: e for e in json.load(open(sys.argv[1]))['expectations']}
want = {'always holds': True, 'always fails': False, 'never holds': True, 'never fails': False,
        'eventually holds': True, 'eventually fails': False, 'within holds': True, 'within fails': False,
        'within, never on': False, 'during holds': True}
for k, ok in want.items():
    assert v[k]['ok'] == ok, (k, v[k])
assert abs(v['never fails']['t_s'] - 1.001) < 1e-9, v['never fails']
assert abs(v['eventually holds']['t_s'] - 2.001) < 1e-9, v['eventually holds']
assert abs(v['within holds']['margin'] - 0.3) < 0.0011, v['within holds']
assert abs(v['always holds']['margin'] - 0.5) < 1e-9, v['always holds']   # 3.5 - t at its end, 3 s
assert abs(v['and binds tighter than or']['t_s'] - 2.501) < 1e-9, v['and binds tighter than or']
assert abs(v['not and parentheses']['t_s'] - 2.0) < 1e-9, v['not and parentheses']
assert abs(v['abs, minus, a value name']['t_s'] - 2.501) < 1e-9, v['abs, minus, a value name']
u = v['unknown until the first frame']
assert u['ok'] and u['why'].startswith('held over') and 0 < int(u['why'].split()[2]) < 3001, u
PY
	fail "expectation kinds (exit $rc): $(cat "$W/kinds/verdict.json" 2>/dev/null | head -c 1500)"

# a realtime scenario: not valid exactly when it missed more deadlines than
# its budget (0), and then nothing passes
"$HIL" test "$ROOT/tests/faults/realtime.yaml" --out "$W/rt" --quiet > /dev/null 2>&1
rc=$?
python3 - "$W/rt" "$rc" <<'PY' && pass "realtime scenario: valid exactly when it kept its deadlines (exit $rc)" ||
import json, sys
v = json.load(open(sys.argv[1] + '/verdict.json'))
m = json.load(open(sys.argv[1] + '/manifest.json'))
over = m['overruns'] > 0
assert v['valid'] == (not over), (v['valid'], m['overruns'])
assert v['verdict'] == ('invalid' if over else 'pass'), v['verdict']
assert int(sys.argv[2]) == (1 if over else 0), sys.argv[2]
if over:
    assert not any(e['ok'] for e in v['expectations'])
print(f"realtime scenario: {m['overruns']} overruns of {m['ticks']} ticks, verdict {v['verdict']}")
PY
	fail "realtime scenario validity (exit $rc)"

# bad scenarios: exit 2 at their line and column
nbad=0
for f in "$ROOT"/tests/faults/bad/*.yaml; do
	want=$(head -1 "$f" | sed 's/^# want: //')
	pos=${want%% *}
	msg=${want#* }
	"$HIL" test "$f" --out "$W/bad" > "$W/bad.txt" 2>&1
	rc=$?
	b=$(basename "$f")
	if [ $rc -ne 2 ]; then
		fail "$b: exit $rc, want 2: $(cat "$W/bad.txt")"
	elif [ "$pos" != "-" ] && { ! grep -q "$b:$pos: error: " "$W/bad.txt" || ! grep -qF "$msg" "$W/bad.txt"; }; then
		fail "$b: want $pos: $msg, got: $(cat "$W/bad.txt")"
	elif [ "$pos" = "-" ] && ! grep -qE "$msg" "$W/bad.txt"; then
		fail "$b: want $msg, got: $(cat "$W/bad.txt")"
	else
		nbad=$((nbad + 1))
	fi
done
[ $nbad -ge 15 ] && pass "$nbad bad scenarios refused at their line and column" || fail "only $nbad bad scenarios refused right"

# DDS: every fault activation is an event on rt/ROBOT/events (domain 7,
# loopback only: the project's local Cyclone configuration)
export CYCLONEDDS_URI=file://$ROOT/configs/cyclonedds-local.xml
# (the monitor runs until the test is over, however long a busy machine
# makes it, and a moment more for the last samples to arrive)
"$HIL" monitor --robot manta --domain 7 --json --duration 300 > "$W/mon.jsonl" 2> "$W/mon.err" &
mon=$!
sleep 2
"$HIL" test "$SC/manta_supply_sag.yaml" --dds --domain 7 --out "$W/dds" --quiet > /dev/null 2>&1
sleep 1.5
kill -INT $mon
wait $mon
got=$(grep '"topic":"events"' "$W/mon.jsonl" | grep -o '"what":"sag_[lr]1 o[nf]*"' | sort | uniq -c | tr -s ' ' | tr '\n' ';')
[ "$got" = ' 2 "what":"sag_l1 off"; 2 "what":"sag_l1 on"; 2 "what":"sag_r1 off"; 2 "what":"sag_r1 on";' ] &&
	pass "--dds: the 8 fault activations as events on DDS" || fail "--dds events: '$got' $(head -c 300 "$W/mon.err")"

"$HIL" test "$SC"/*.yaml --check > "$W/check.txt" 2>&1 && grep -q "$n_sc scenario(s) read and checked, 0 not" "$W/check.txt" &&
	[ ! -e out/test ] && pass "--check reads every example, runs nothing" || fail "--check: $(tail -3 "$W/check.txt")"

"$HIL" test --help | grep -q "within_s: T, after: FAULT" && "$HIL" faults --list | grep -q "actuator.servo_jam" &&
	pass "hil test --help, hil faults --list" || fail "help / list"
"$HIL" test > /dev/null 2>&1; [ $? = 2 ] && pass "no scenario: exit 2" || fail "no scenario: not exit 2"

# a controller that dies: the run stops at once and is not valid (not a
# lockstep time-out at every sync)
t0=$(date +%s)
"$HIL" test "$SC/manta_encoder_lost.yaml" --ctrl 'sleep 0.3; exit 3' --out "$W/dead" > "$W/dead.txt" 2>&1
rc=$?
[ $rc = 1 ] && [ $(($(date +%s) - t0)) -lt 20 ] && grep -q "the controller exited with status 3" "$W/dead.txt" &&
	grep -q '"verdict": "invalid"' "$W/dead/verdict.json" && pass "a controller that exits: the run stops, not valid" ||
	fail "dead controller: exit $rc: $(cat "$W/dead.txt")"

echo "hil test: $fails failure(s)"
[ "$fails" = 0 ]
