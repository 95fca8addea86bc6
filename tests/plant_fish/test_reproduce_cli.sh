#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# test_reproduce_cli.sh HIL - `hil reproduce fish`: --set, --panel, bad input.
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
"$HIL" reproduce fish --set panel_span_m=0.2 >"$T/o" 2>"$T/e"
rc=$?
[ $rc -eq 2 ] && grep -q "outside \[0.005, 0.05\]" "$T/e" && ok "--set out of range (exit 2)" ||
	fail "--set out of range: exit $rc: $(cat "$T/e")"
"$HIL" reproduce fish --fit-iter 0 >"$T/o" 2>"$T/e"
[ $? -eq 2 ] && ok "--fit-iter 0 refused" || fail "--fit-iter 0 accepted"

# --set changes the model: a heavier tail plate drag slows C's turn from rest
"$HIL" reproduce fish --quick --json >"$T/base.json" || fail "reproduce fish --json"
"$HIL" reproduce fish --quick --json --set cd_normal_tail=3 >"$T/set.json" || fail "--set run"
pick() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print([c['model'] for c in d['checks'] if c['name']==sys.argv[2]][0])" "$@"; }
b=$(pick "$T/base.json" rest.C.dtheta) s=$(pick "$T/set.json" rest.C.dtheta)
python3 -c "import sys; sys.exit(0 if float(sys.argv[2]) < float(sys.argv[1]) - 1 else 1)" "$b" "$s" &&
	ok "--set cd_normal_tail=3: C from rest $b -> $s deg" || fail "--set had no effect: $b -> $s"

# --panel: the four robots with the panel fidelity, every figure finite, the
# paper's order of the turn from rest
"$HIL" reproduce fish --quick --panel --json >"$T/panel.json" || fail "reproduce fish --panel"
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
echo "$fails failed"
[ $fails -eq 0 ]
