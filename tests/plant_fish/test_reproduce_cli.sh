#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# test_reproduce_cli.sh HIL - the fish's command-line faces: `hil reproduce
# fish` (--set, --panel, bad input) and `hil run --fidelity`.
set -u
HIL=$1
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
fail() { echo "FAIL $*"; fails=$((fails + 1)); }
ok() { echo "ok   $*"; }

# bad input: a name it does not know lists the names; a value out of range names the range
"$HIL" reproduce fish --set no_such=1 >"$T/o" 2>"$T/e"
rc=$?
[ $rc -eq 2 ] && grep -q "cd_normal_body" "$T/e" && ok "unknown --set name (exit 2, names listed)" ||
	fail "unknown --set name: exit $rc: $(head -c 200 "$T/e")"
"$HIL" reproduce fish --set panel_span_m=0.5 >"$T/o" 2>"$T/e"
rc=$?
[ $rc -eq 2 ] && grep -q "outside \[0.005, 0.2\]" "$T/e" && ok "--set out of range (exit 2)" ||
	fail "--set out of range: exit $rc: $(cat "$T/e")"
"$HIL" reproduce fish --set panel_dt_s=0.0025 >"$T/o" 2>"$T/e"
rc=$?
[ $rc -eq 2 ] && grep -q "not a whole number of the plant's 1 ms steps" "$T/e" &&
	ok "--set panel_dt_s off the 1 ms grid refused (exit 2)" ||
	fail "--set panel_dt_s=0.0025: exit $rc: $(cat "$T/e")"
"$HIL" reproduce fish --fit-iter 0 >"$T/o" 2>"$T/e"
[ $? -eq 2 ] && ok "--fit-iter 0 refused" || fail "--fit-iter 0 accepted"

# --set changes the model: a heavier tail plate drag slows C's turn from rest
# (the base is the --panel run below, whose checks are the defaults')
"$HIL" reproduce fish --quick --panel --json --out "$T/plots" >"$T/panel.json" || fail "reproduce fish --panel"
cp "$T/panel.json" "$T/base.json"
"$HIL" reproduce fish --quick --json --set cd_normal_tail=3 >"$T/set.json" || fail "--set run"
pick() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print([c['model'] for c in d['checks'] if c['name']==sys.argv[2]][0])" "$@"; }
b=$(pick "$T/base.json" rest.C.dtheta) s=$(pick "$T/set.json" rest.C.dtheta)
python3 -c "import sys; sys.exit(0 if float(sys.argv[2]) < float(sys.argv[1]) - 1 else 1)" "$b" "$s" &&
	ok "--set cd_normal_tail=3: C from rest $b -> $s deg" || fail "--set had no effect: $b -> $s"

# the whole report, byte for byte: `hil reproduce fish --json` against the
# sha256 of its output when the plant, its defaults or the checks last changed
# on purpose.  After such a change, read the report's diff against the one
# before, then take the new sum from
#   build/tools/hil reproduce fish --json | sha256sum
# Another architecture or libm may round differently: x86-64 only.
JSON_SHA256=c9702eb492538b0e2309d2b742c33bb75d0c4c928b32f05198b26d12a978aeab
if [ "$(uname -m)" = x86_64 ]; then
	"$HIL" reproduce fish --json >"$T/full.json" || fail "reproduce fish --json"
	got=$(sha256sum "$T/full.json" | cut -d' ' -f1)
	[ "$got" = "$JSON_SHA256" ] && ok "reproduce fish --json: the report unchanged (sha256)" ||
		fail "reproduce fish --json: sha256 $got, want $JSON_SHA256 (rest.D.dtheta $(pick "$T/full.json" rest.D.dtheta); see the comment above it)"
else
	echo "skip reproduce fish --json sha256 (not x86-64)"
fi

# --panel: the four robots with the panel fidelity, every figure finite, the
# paper's order of the turn from rest
python3 - "$T/panel.json" <<'PY' && ok "--panel: 12 turns and 3 tail phases, finite, D > C > B > A from rest" || fail "--panel JSON"
import json, math, sys
d = json.load(open(sys.argv[1]))
p = d["panel_fidelity"]
turns = [x for x in p if x["experiment"] != "swim"]
assert len(turns) == 12 and len(p) == 15, len(p)
for x in p:
    for k, v in x.items():
        if isinstance(v, float):
            assert math.isfinite(v), (x, k)
rest = {x["robot"]: x["panel_deg"] for x in turns if x["experiment"] == "rest"}
assert rest["D"] > rest["C"] > rest["B"] > rest["A"], rest
PY
# the swim-ups: each robot's speed and time in the JSON, and each robot's
# check agrees with them (a swim-up that gives up at 60 s fails it)
python3 - "$T/base.json" <<'PY' && ok "swim-ups: 4 robots in the JSON, each check agrees with its speed" || fail "swim-up JSON"
import json, sys
d = json.load(open(sys.argv[1]))
su = {x["robot"]: x for x in d["swim_up"]}
assert sorted(su) == ["A", "B", "C", "D"], su
chk = {c["name"]: c for c in d["checks"]}
for r, x in su.items():
    c = chk["swim.%s.mean_speed_reaches_10cm/s" % r]
    assert c["pass"] == (x["v_mps"] >= 0.095) and 0 < x["t_s"] <= 60, (r, x, c)
PY
# --out: the seven plots, each well-formed SVG with its curves; the swim-up
# plot has the four robots and the 10 cm/s line
python3 - "$T/plots" <<'PY' && ok "--out: 7 SVG plots, the swim-ups' with 4 robots and the 10 cm/s line" || fail "--out plots"
import os, sys, xml.etree.ElementTree as ET
d = sys.argv[1]
want = ["heading_rest", "heading_speed", "heading_burst", "path_speed", "path_burst", "swim_up", "apm_lag"]
assert sorted(os.listdir(d)) == sorted(w + ".svg" for w in want), os.listdir(d)
for w in want:
    root = ET.parse(os.path.join(d, w + ".svg")).getroot()
    lines = [e for e in root.iter() if e.tag.endswith("polyline")]
    assert lines, w
    if w == "swim_up":
        assert len(lines) == 5, len(lines)
        for e in lines:
            pts = [tuple(map(float, p.split(","))) for p in e.get("points").split()]
            assert len(pts) >= 2, pts
PY
"$HIL" reproduce fish --quick --json --set tail_depth_C1_m=0.012 >"$T/c1.json" || fail "--set tail_depth_C1_m run"
python3 - "$T/c1.json" <<'PY' && ok "a shallower C segment: C never swims up to 10 cm/s, and its check fails" || fail "C's swim-up check at 1.2 cm"
import json, sys
d = json.load(open(sys.argv[1]))
c = [x for x in d["swim_up"] if x["robot"] == "C"][0]
chk = [x for x in d["checks"] if x["name"] == "swim.C.mean_speed_reaches_10cm/s"][0]
assert c["v_mps"] < 0.095 and c["t_s"] >= 59.9 and not chk["pass"], (c, chk)
PY
# hil run --fidelity: the plant line names the fidelity; --variant keeps it;
# the manta has none; an unknown one is refused
CFG=$(cd "$(dirname "$0")/../../configs" && pwd)/fish.yaml
MCFG=$(dirname "$CFG")/manta.yaml
"$HIL" run "$CFG" --variant B --fidelity panel --check 2>&1 | grep -q "plant fish B/panel" &&
	ok "run --variant B --fidelity panel" || fail "run --fidelity panel: $("$HIL" run "$CFG" --variant B --fidelity panel --check 2>&1 | head -1)"
sed 's/^  fidelity: reduced.*/  fidelity: panel/' "$CFG" > "$T/fp.yaml"
sed -i "s|dbc: fish.dbc|dbc: $(dirname "$CFG")/fish.dbc|" "$T/fp.yaml"
"$HIL" run "$T/fp.yaml" --variant C --check 2>&1 | grep -q "plant fish C/panel" &&
	ok "config fidelity: panel kept by --variant C" || fail "--variant dropped the config's fidelity: $("$HIL" run "$T/fp.yaml" --variant C --check 2>&1 | head -1)"
"$HIL" run "$MCFG" --fidelity panel --check >/dev/null 2>"$T/e"
[ $? -eq 2 ] && grep -q "one fidelity" "$T/e" && ok "manta --fidelity panel refused" || fail "manta panel: $(cat "$T/e")"
"$HIL" run "$CFG" --fidelity exact --check >/dev/null 2>"$T/e"
[ $? -eq 2 ] && ok "--fidelity exact refused" || fail "--fidelity exact accepted"

# hil panel --lag-reading: an unknown reading is refused with the four names;
# an absolute reading needs a tail amplitude above the body's; the sweep names
# its reading, and for abs-lead the hinge leads the body (negative lag) by more
# than the quoted lag at 90 deg, by exactly it at 180 deg
"$HIL" panel --motion bodytail --lag-reading sideways >/dev/null 2>"$T/e"
[ $? -eq 2 ] && grep -q "lag, lead, abs-lag or abs-lead" "$T/e" && ok "panel --lag-reading sideways refused" ||
	fail "panel --lag-reading sideways: $(cat "$T/e")"
"$HIL" panel --motion bodytail --lag-reading abs-lag --tail-amp 10 >/dev/null 2>"$T/e"
[ $? -eq 2 ] && grep -q "tail-amp > 15" "$T/e" && ok "panel abs-lag with a 10 deg tail refused" ||
	fail "panel abs-lag --tail-amp 10: $(cat "$T/e")"
"$HIL" panel --motion bodytail --shed-frac 3 >/dev/null 2>"$T/e"
[ $? -eq 2 ] && grep -q "shed-frac '3': expected a number in \[0.05, 1.5\]" "$T/e" &&
	ok "panel --shed-frac 3 refused with its range" || fail "panel --shed-frac 3: $(cat "$T/e")"
a=$("$HIL" panel --motion bodytail --tail-lag 60 --periods 3 --every 1000 --json | python3 -c "import json,sys; print(json.load(sys.stdin)['apm'])")
b=$("$HIL" panel --motion bodytail --tail-lag 60 --periods 3 --every 1000 --json --shed-frac 1.2 | python3 -c "import json,sys; print(json.load(sys.stdin)['apm'])")
[ -n "$a" ] && [ -n "$b" ] && [ "$a" != "$b" ] && ok "panel --shed-frac moves the shed vortex: AP_m $a -> $b" ||
	fail "panel --shed-frac had no effect: '$a' '$b'"
# --pivot: the point the body-and-tail foil turns about and takes its moment
# about; unset it is the rotor's 0.3 c, and a pitch run keeps its 0.25 c
apm() { "$HIL" panel --motion bodytail --periods 3 --every 1000 --json "$@" |
	python3 -c "import json,sys; print(json.load(sys.stdin)['apm'])"; }
p0=$(apm --tail-amp 0); p3=$(apm --tail-amp 0 --pivot 0.3); p42=$(apm --tail-amp 0 --pivot 0.42)
[ -n "$p0" ] && [ "$p0" = "$p3" ] && [ -n "$p42" ] && [ "$p42" != "$p0" ] &&
	ok "panel bodytail --pivot: 0.3 c by default ($p0), 0.42 c moves it ($p42)" ||
	fail "panel bodytail --pivot: default '$p0', 0.3 '$p3', 0.42 '$p42'"
cmp -s <("$HIL" panel --motion pitch --periods 1) <("$HIL" panel --motion pitch --periods 1 --pivot 0.25) &&
	ok "panel pitch keeps --pivot 0.25 c by default" || fail "panel pitch's default pivot moved"
"$HIL" panel --motion heave --lag-reading lead >/dev/null 2>"$T/e"
[ $? -eq 2 ] && ok "panel --lag-reading without bodytail refused" || fail "panel heave --lag-reading accepted"
"$HIL" panel --motion bodytail --apm-sweep --lag-reading abs-lead --panels 32 --steps-per-period 60 --json >"$T/sw.json" 2>"$T/e" ||
	fail "panel --apm-sweep --lag-reading abs-lead: $(cat "$T/e")"
python3 - "$T/sw.json" <<'PY' && ok "panel sweep abs-lead: reading named, hinge lags -109.5/-180 deg at 90/180" || fail "panel sweep JSON"
import json, math, sys
d = json.load(open(sys.argv[1]))
assert d["lag_reading"] == "abs-lead", d["lag_reading"]
sw = {x["lag_deg"]: x for x in d["sweep"]}
assert len(sw) == 19
# 45 deg tail, body 15 deg: the absolute tail rate leads the body's by 90 deg
# when the hinge leads by 180 - atan(sqrt(45^2 - 15^2) / 15) = 109.47 deg
assert abs(sw[90]["hinge_lag45_deg"] + 109.47) < 0.01, sw[90]
assert abs(abs(sw[180]["hinge_lag45_deg"]) - 180) < 0.01, sw[180]
for x in d["sweep"]:
    assert math.isfinite(x["apm_30"]) and math.isfinite(x["apm_45"]), x
PY

echo "$fails failed"
[ $fails -eq 0 ]
