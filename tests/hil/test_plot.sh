#!/bin/bash
# SPDX-License-Identifier: GPL-3.0-or-later
# hil plot: a state CSV whose track is known (a circle of 2 m, sinking 1 m,
# turning at 1 rad/s so its heading wraps) gives the track seen from above
# on one scale both ways, the depth profile growing downwards, the heading
# unwrapped, and no position-against-time plot; a file without a position
# still gets its position plot; a bad file is refused at its line.
# usage: test_plot.sh HIL
set -u
HIL=$1
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
fails=0
pass() { echo "ok   $*"; }
fail() { echo "FAIL $*"; fails=$((fails + 1)); }
awk 'BEGIN {
	print "t [s],pos.n [m],pos.e [m],pos.d [m],heading [rad],vel.u [m/s]"
	pi = atan2(0, -1)
	for (k = 0; k <= 700; k++) {
		t = k * 0.01; h = t; while (h > pi) h -= 2 * pi
		printf "%.3f,%.6f,%.6f,%.6f,%.6f,%.3f\n", t, 2 * sin(t), 2 - 2 * cos(t), t / 7, h, 2
	}
}' > "$W/state.csv"
"$HIL" plot "$W/state.csv" --out "$W/p" > "$W/out.txt" 2> "$W/err.txt" || fail "hil plot: $(cat "$W/err.txt")"
python3 - "$W/p" <<'PY'
import re, sys, os
d = sys.argv[1]
def poly(name):
    s = open(os.path.join(d, name)).read()
    m = re.search(r"<polyline[^>]*points='([^']*)'", s)
    return [tuple(map(float, p.split(','))) for p in m.group(1).split()]
bad = []
if os.path.exists(os.path.join(d, 'position.svg')):
    bad.append('position.svg drawn beside the track')
tr = poly('track.svg')
xs = [p[0] for p in tr]; ys = [p[1] for p in tr]
wx, wy = max(xs) - min(xs), max(ys) - min(ys)   # a circle: as wide as high on one scale
if not (abs(wx - wy) < 0.02 * wx):
    bad.append(f'track not on one scale: {wx:.1f} x {wy:.1f} px')
# east to the right: the start (0, 0) is the circle's westmost point;
# north up: its northmost (t = pi/2, row 157) is the top of the page
if not (abs(tr[0][0] - min(xs)) < 1.0 and abs(tr[157][1] - min(ys)) < 1.0):
    bad.append(f'track: the start at x {tr[0][0]} px (left {min(xs)}), north at y {tr[157][1]} (top {min(ys)})')
pr = poly('profile.svg')
if not all(b[1] >= a[1] - 1e-9 for a, b in zip(pr, pr[1:])) or not pr[-1][1] > pr[0][1] + 100:
    bad.append('profile: the depth does not grow downwards')
if not all(b[0] >= a[0] - 1e-9 for a, b in zip(pr, pr[1:])):
    bad.append('profile: the distance travelled goes back')
hd = poly('heading.svg')   # 7 rad of turning: one rising line, no wrap back
if not all(b[1] <= a[1] + 1e-9 for a, b in zip(hd, hd[1:])):
    bad.append('heading: not unwrapped (it jumps back)')
print('\n'.join(bad) if bad else 'fine')
sys.exit(1 if bad else 0)
PY
[ $? = 0 ] && pass "track on one scale with north up, depth profile downwards, heading unwrapped, no position plot" \
	|| fail "the track's plots (above)"
grep -q 'track.svg' "$W/out.txt" && grep -q 'profile.svg' "$W/out.txt" && grep -q 'heading.svg' "$W/out.txt" \
	&& pass "hil plot names each file it wrote" || fail "hil plot's output: $(cat "$W/out.txt")"
# no position: nothing of the track, the time plots as before
cut -d, -f1,6 "$W/state.csv" > "$W/speed.csv"
"$HIL" plot "$W/speed.csv" --out "$W/q" > /dev/null 2>&1 && [ -f "$W/q/speed.svg" ] && [ ! -f "$W/q/track.svg" ] \
	&& pass "no position columns: speed.svg alone" || fail "a file without position: $(ls "$W/q" 2>&1)"
# a position without a heading or depth: the track, no profile, and pos.* not against time
cut -d, -f1-3 "$W/state.csv" > "$W/ne.csv"
"$HIL" plot "$W/ne.csv" --out "$W/r" > /dev/null 2>&1 && [ -f "$W/r/track.svg" ] && [ ! -f "$W/r/profile.svg" ] &&
	[ ! -f "$W/r/position.svg" ] && pass "north and east alone: the track, no profile" || fail "pos.n/pos.e alone: $(ls "$W/r" 2>&1)"
# a bad row is refused at its line and column
{ head -3 "$W/state.csv"; echo "0.03,1,x,0,0,2"; } > "$W/bad.csv"
"$HIL" plot "$W/bad.csv" --out "$W/b" > /dev/null 2> "$W/bad.err"
rc=$?
[ $rc = 2 ] && grep -q "bad.csv:4: error: column 3 (pos.e) is not a number" "$W/bad.err" \
	&& pass "a bad row refused at its line and column (exit 2)" || fail "bad row: exit $rc, $(cat "$W/bad.err")"
[ $fails = 0 ] || exit 1
