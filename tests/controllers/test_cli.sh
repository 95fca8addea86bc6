#!/bin/sh
# SPDX-License-Identifier: GPL-3.0-or-later
#
# The controllers' command line on the host (no CAN needed): --help teaches,
# --check resolves a schedule, bad input exits 2 naming file:line:col and the
# field, a runtime failure (an interface that is not there) exits 1.
#
# usage: test_cli.sh MANTA_CTRL FISH_CTRL SOURCE_ROOT
set -u
MANTA=$1
FISH=$2
ROOT=$3
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
fails=0
pass() { echo "ok   $*"; }
fail() { echo "FAIL $*"; fails=$((fails + 1)); }
MDBC=$ROOT/configs/manta.dbc
FDBC=$ROOT/configs/fish.dbc

# expect STATUS PATTERN CMD...: exit status and a stderr line matching PATTERN
expect() {
	want=$1 pat=$2
	shift 2
	"$@" > "$W/out" 2> "$W/err"
	got=$?
	if [ "$got" = "$want" ] && grep -q -- "$pat" "$W/err"; then
		pass "exit $want, '$pat': $(head -1 "$W/err")"
	else
		fail "$*: exit $got (want $want), stderr:"; cat "$W/err"
	fi
}

"$MANTA" --help > "$W/help" 2>&1 && grep -q -- '--mode' "$W/help" && grep -q 'beta_l' "$W/help" &&
	grep -q 'lockstep' "$W/help" && grep -q 'kff' "$W/help" &&
	pass "manta-ctrl --help lists options, schedule keys and gains" || fail "manta-ctrl --help"
"$FISH" --help > "$W/help" 2>&1 && grep -q 'burst' "$W/help" && grep -q 't_on' "$W/help" &&
	pass "fish-ctrl --help lists the strategies" || fail "fish-ctrl --help"

cat > "$W/m.sched" <<'EOF'
# forward, then pitch, then a pivot turn
gains kp=25
0   f=1 beta_l=45 beta_r=45
5   psi_m=20 psi_b=280 depth=0.8
10  beta_l=60 beta_r=-60 depth=off tail=5
EOF
"$MANTA" --dbc "$MDBC" --schedule "$W/m.sched" --check --gain ki=35 > "$W/out" 2> "$W/err"
if [ $? = 0 ] && grep -q 'kp=25 ki=35' "$W/out" &&
   grep -q '^10 f=1 beta_l=60 beta_r=-60 psi_m=20 psi_b=280 depth=off tail=5$' "$W/out"; then
	pass "--check: header gains, --gain override, values carried forward"
else
	fail "--check:"; cat "$W/out" "$W/err"
fi
printf 'gains kp=4\n0 mode=spin omega=300\n3 mode=burst t_on=1 t_off=0.5\n' > "$W/f.sched"
"$FISH" --dbc "$FDBC" --schedule "$W/f.sched" --check > "$W/out" 2> "$W/err" &&
	grep -q '^3 mode=burst omega=300 ' "$W/out" && pass "fish --check" || { fail "fish --check"; cat "$W/out" "$W/err"; }

# the shipped example schedules are valid
for f in "$ROOT"/controllers/schedules/*.sched; do
	case $(basename "$f") in
	manta_*) prog=$MANTA dbc=$MDBC ;;
	fish_*) prog=$FISH dbc=$FDBC ;;
	*) continue ;;
	esac
	"$prog" --dbc "$dbc" --schedule "$f" --check > /dev/null 2> "$W/err" &&
		pass "example $(basename "$f") valid" || { fail "example $f:"; cat "$W/err"; }
done

printf '0 f=1\n\n2 f=1 beta_l=400\n' > "$W/bad1"
expect 2 "bad1:3:7: error: beta_l: 400 deg outside" "$MANTA" --dbc "$MDBC" --schedule "$W/bad1" --check
printf '0 mode=spin\n1 mode=dance\n' > "$W/bad2"
expect 2 "bad2:2:3: error: mode: expected one of spin|sine|burst|rest" "$FISH" --dbc "$FDBC" --schedule "$W/bad2" --check
printf '0 f=1\n1 speed=3\n' > "$W/bad3"
expect 2 "bad3:2:3: error: unknown key 'speed'" "$MANTA" --dbc "$MDBC" --schedule "$W/bad3" --check
expect 2 "nonexistent.sched" "$MANTA" --dbc "$MDBC" --schedule "$W/nonexistent.sched" --check
expect 2 "nonexistent.dbc" "$MANTA" --dbc "$W/nonexistent.dbc" --schedule "$W/m.sched" --check
expect 2 "fish.dbc: message MotorCmd_L1 not in the catalog" "$MANTA" --dbc "$FDBC" --schedule "$W/m.sched" --check
expect 2 "\-\-mode: expected realtime or lockstep, got 'fast'" "$MANTA" --dbc "$MDBC" --schedule "$W/m.sched" --iface vcan0 --mode fast
expect 2 "\-\-period-ms: expected" "$MANTA" --dbc "$MDBC" --schedule "$W/m.sched" --iface vcan0 --period-ms 0
expect 2 "\-\-gain: unknown key 'kq'" "$MANTA" --dbc "$MDBC" --schedule "$W/m.sched" --iface vcan0 --gain kq=1
expect 2 "\-\-gain: vmax: expected a number" "$FISH" --dbc "$FDBC" --schedule "$W/f.sched" --iface vcan0 --gain vmax=high
expect 2 "\-\-iface is required" "$MANTA" --dbc "$MDBC" --schedule "$W/m.sched"
expect 2 "unknown option '--frobnicate'" "$MANTA" --frobnicate
expect 2 "\-\-dbc needs a value" "$MANTA" --dbc
expect 1 "can_sock_open no-such-if0" "$MANTA" --dbc "$MDBC" --schedule "$W/m.sched" --iface no-such-if0 --duration 0.1

echo "controllers cli: $fails failure(s)"
[ "$fails" = 0 ]
