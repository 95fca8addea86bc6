#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
#
# `hil explain` as a user meets it:
#   - a hidden delay is named and fitted, the JSON carries the fields the
#     documentation promises, a form (a) recording (can.log) gives the same
#     answer as form (b);
#   - the extended config loads in the bridge as is (`hil run --check`) and
#     carries the fitted term; the report and its plots are written;
#   - the shuffled library order gives the same answer;
#   - a log without the controller's commands, or with a gap in them, is
#     replayed in closed loop through the reference controller and gives
#     the delay too;
#   - the fish D's passive tail: a rigid-foil model on a tailed record, and a
#     jammed hinge against a free-tail model, are both named passive_tail;
#     data rows slower than the commands are said by simulate and explain;
#     on the panel fidelity's record against the reduced rigid foil (data
#     from another model) the verdict is unexplained, with passive_tail
#     named as the largest gain not accepted; a CAN log of robot D, whose
#     hinge angles are quantized, restarts the replay from them as bounds
#     and its 5 % lighter added mass is fitted; robot C's CAN log, whose
#     hinges hit their stops a tick from the model's, has its added mass
#     named once the samples next to the impacts are left out;
#   - a film's slack width off its default is fitted once the gain moves,
#     a candidate that trades one channel for another is refused
#     and says which, a fit past its plausible range is refused (unexplained,
#     the reason naming it), and a centre of buoyancy far off (hundreds of times the
#     noise) is reached by the coarse scan;
#   - bad input is refused with exit status 2 and a message naming the file
#     and line (a bad number), the option (a missing one), or why (no
#     channel with a known noise level).
#
# usage: test_explain_cli.sh HIL_EXECUTABLE SOURCE_ROOT [PART]
# PART 1 (the manta record and its forms, mid-run start, bad input), 2 (the
# shuffled library, closed-loop replay, the fish, the pivot), 3 (robot D:
# the passive tail both ways, its CAN log, sparse rows, the panel-fidelity
# record) or 4 (a parameter dead at the neutral, a trade refused, a fit past
# its plausible range, two effects on one channel fitted as a pair, a large
# effect reached)
# runs a part of it, so that the parts run side by side; none runs all.
set -u
HIL=$1
ROOT=$2
part=${3:-all}
want() { [ "$part" = all ] || [ "$part" = "$1" ]; }
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
fails=0
pass() { echo "ok   $*"; }
fail() { echo "FAIL $*"; fails=$((fails + 1)); }
# the first effect's name in a JSON answer ("" when none)
first_effect() { sed -n '/"effects"/,/"candidates"/p' "$1" | grep -o '"name": "[a-z_]*"' | head -1 | sed 's/.*: "//; s/"//'; }

sed -e "s|^  params:.*|  params: {sensor.acc_bias_sd_mps2: 0, sensor.gyro_bias_sd_radps: 0}|" \
    -e "s|^  dbc: \([^ ]*\).*|  dbc: $ROOT/configs/\1|" "$ROOT/configs/manta.yaml" > "$W/base.yaml"
SCHED=$ROOT/controllers/schedules/manta_forward.sched
if [ "$part" != 3 ] && [ "$part" != 4 ]; then   # parts 3 and 4 need no such manta record
"$HIL" simulate "$W/base.yaml" --schedule "$SCHED" --set delay.delay_s=0.004 --seed 3 --duration 6 \
	--state-rate 1000 --out "$W/b" 2>/dev/null || fail "simulate form b"
"$HIL" simulate "$W/base.yaml" --schedule "$SCHED" --set delay.delay_s=0.004 --seed 3 --duration 6 \
	--form a --out "$W/a" 2>/dev/null || fail "simulate form a"
fi

if want 1; then
"$HIL" explain --config "$W/base.yaml" --data "$W/b" --json --report "$W/rep" \
	--out-config "$W/ext.yaml" > "$W/b.json" 2> "$W/b.err"
rc=$?
[ $rc -eq 0 ] && pass "explain exits 0" || fail "explain exited $rc: $(tail -3 "$W/b.err")"
grep -q '"verdict": "effect"' "$W/b.json" && pass "verdict effect" || fail "verdict: $(grep -o '"verdict": "[a-z]*"' "$W/b.json")"
first=$(first_effect "$W/b.json")
[ "$first" = delay ] && pass "the effect is the delay" || fail "first effect '$first', not delay"
d=$(grep -o '"delay.delay_s": [0-9.e-]*' "$W/b.json" | head -1 | sed 's/.*: //')
awk -v d="$d" 'BEGIN { exit !(d > 0.0036 && d < 0.0044) }' && pass "delay fitted $d s (0.004)" \
	|| fail "delay fitted '$d' s, not within 10 % of 0.004"
for k in rms_before rms_after p_value gain_pct '"sd"' '"candidates"' '"channels"' xcorr_lag_s; do
	grep -q "$k" "$W/b.json" || fail "JSON lacks $k"
done
pass "JSON fields"
[ -s "$W/rep/report.md" ] && [ -s "$W/rep/fit_0.svg" ] && [ -s "$W/rep/resid_0.svg" ] \
	&& pass "report and plots" || fail "report or plots missing"
grep -q "delay.delay_s: 0.00" "$W/ext.yaml" && pass "extended config carries the delay" \
	|| fail "extended config: $(grep params "$W/ext.yaml")"
"$HIL" run "$W/ext.yaml" --check > "$W/check.out" 2>&1 && pass "the bridge loads the extended config" \
	|| fail "hil run --check on the extended config: $(tail -3 "$W/check.out")"


"$HIL" explain --config "$W/base.yaml" --data "$W/a" --json --quiet > "$W/a.json" 2> "$W/a.err"
afirst=$(first_effect "$W/a.json")
[ "$afirst" = delay ] && grep -q '"sparse_commands": \[\]' "$W/a.json" && grep -q '"sparse_commands": \[\]' "$W/b.json" \
	&& pass "form (a): the delay too; neither form's commands called sparse" \
	|| fail "form (a): '$afirst' ($(tail -2 "$W/a.err")) $(grep -o '"sparse_commands": [^]]*' "$W/a.json" "$W/b.json")"
fi

if want 2; then
# the library in a shuffled order: the same answer as in order (part 1 asserts
# that the answer in order is the delay)
"$HIL" explain --config "$W/base.yaml" --data "$W/b" --json --quiet --shuffle 9 > "$W/s.json" 2>/dev/null
sfirst=$(first_effect "$W/s.json")
[ "$sfirst" = delay ] && pass "shuffled library: same answer (the delay)" || fail "shuffled: '$sfirst', not delay"

# closed-loop replay: a log without the controller's command frames, and one
# with a second of them lost, are replayed through the reference controller
delay_of() { grep -o '"delay.delay_s": [0-9.e-]*' "$1" | head -1 | sed 's/.*: //'; }
mkdir -p "$W/nocmd" "$W/gap"
grep -v -E ' (10[0-3]|12[0-4])#' "$W/a/can.log" > "$W/nocmd/can.log"
awk '{ t = substr($1, 2) + 0 } !(t >= 2.0 && t < 3.0 && $3 ~ /^(10[0-3]|12[0-4])#/)' "$W/a/can.log" > "$W/gap/can.log"
cp "$W/a/tracking.csv" "$W/nocmd/"; cp "$W/a/tracking.csv" "$W/gap/"
"$HIL" explain --config "$W/base.yaml" --data "$W/nocmd" --schedule "$SCHED" --json --quiet \
	> "$W/nocmd.json" 2> "$W/nocmd.err"
grep -q '"closed_loop": true' "$W/nocmd.json" && grep -q '"ports_filled": 13,' "$W/nocmd.json" \
	&& pass "no commands in the log: the controller fills all 13 ports (4 motor voltages and modes, 5 servos)" \
	|| fail "no commands: $(grep -o '"replay": {[^}]*}' "$W/nocmd.json") $(tail -2 "$W/nocmd.err")"
d=$(delay_of "$W/nocmd.json")
[ "$(first_effect "$W/nocmd.json")" = delay ] && awk -v d="$d" 'BEGIN { exit !(d > 0.0036 && d < 0.0044) }' \
	&& pass "closed loop: delay fitted $d s (0.004)" \
	|| fail "closed loop: '$(first_effect "$W/nocmd.json")' $d s ($(grep -o '"verdict": "[a-z]*"' "$W/nocmd.json"))"
"$HIL" explain --config "$W/base.yaml" --data "$W/gap" --schedule "$SCHED" --json --quiet \
	> "$W/gap.json" 2> "$W/gap.err"
# the 1 s gap less the gap limit (5 x 5 ms motor, 5 x 10 ms servo frames): 8 motor
# ports (voltage and mode) x 975 ticks + 5 servos x 950 = 12550
filled=$(grep -o '"port_ticks_filled": [0-9]*' "$W/gap.json" | sed 's/.*: //')
awk -v n="${filled:-0}" 'BEGIN { exit !(n > 12000 && n <= 13000) }' \
	&& pass "a 1 s gap: the controller fills $filled port-ticks" || fail "gap: filled '$filled'"
d=$(delay_of "$W/gap.json")
[ "$(first_effect "$W/gap.json")" = delay ] && awk -v d="$d" 'BEGIN { exit !(d > 0.0036 && d < 0.0044) }' \
	&& pass "gap: delay fitted $d s" || fail "gap: '$(first_effect "$W/gap.json")' $d s"
"$HIL" explain --config "$W/base.yaml" --data "$W/nocmd" --open-loop > /dev/null 2> "$W/ol.err"
rc=$?
[ $rc -eq 2 ] && grep -q "no command channel" "$W/ol.err" && pass "--open-loop without commands: exit 2, why" \
	|| fail "--open-loop without commands: exit $rc, '$(cat "$W/ol.err")'"
"$HIL" explain --config "$W/base.yaml" --data "$W/nocmd" --schedule "$W/none.sched" > /dev/null 2> "$W/ns.err"
rc=$?
[ $rc -eq 2 ] && grep -q -- "--schedule" "$W/ns.err" && pass "a missing --schedule file: exit 2" \
	|| fail "missing schedule: exit $rc, '$(cat "$W/ns.err")'"

# the fish too: its wheel-speed PI closes the loop on a log without MotorCmd_Wheel
sed -e "s|^  params:.*|  params: {gyro_noise.sd_radps: 0.003, sensor.i_noise_a: 0.01}|" \
    -e "s|^  dbc: \([^ ]*\).*|  dbc: $ROOT/configs/\1|" "$ROOT/configs/fish.yaml" > "$W/fish.yaml"
FSCHED=$ROOT/controllers/schedules/fish_swim.sched
"$HIL" simulate "$W/fish.yaml" --schedule "$FSCHED" --set gyro_bias.body_radps=0.004 --seed 4 --duration 8 \
	--form a --out "$W/fa" 2>/dev/null || fail "simulate fish form a"
mkdir -p "$W/fnocmd"
grep -v ' 100#' "$W/fa/can.log" > "$W/fnocmd/can.log"
"$HIL" explain --config "$W/fish.yaml" --data "$W/fnocmd" --schedule "$FSCHED" --json --quiet \
	> "$W/fnocmd.json" 2> "$W/fnocmd.err"
b=$(grep -o '"gyro_bias.body_radps": [0-9.e-]*' "$W/fnocmd.json" | head -1 | sed 's/.*: //')
grep -q '"closed_loop": true' "$W/fnocmd.json" && [ "$(first_effect "$W/fnocmd.json")" = gyro_bias ] \
	&& awk -v b="$b" 'BEGIN { exit !(b > 0.0032 && b < 0.0048) }' \
	&& pass "fish, closed loop: gyro bias fitted $b rad/s (0.004)" \
	|| fail "fish closed loop: '$(first_effect "$W/fnocmd.json")' $b ($(tail -2 "$W/fnocmd.err"))"
# robot D's horizon is 10 ms; a CAN log's hinge angles are quantized (0.01
# deg = 1.745e-4 rad) and restart the replay as bounds, its gyros never
rp=$(grep -o '"replay": {[^}]*}' "$W/fnocmd.json")
echo "$rp" | grep -q '"horizon_s": 0.01, "restart_s": 0.01,' && echo "$rp" | grep -q '"hinge.tail1"' \
	&& echo "$rp" | grep -q '"hinge.tail2"' && ! echo "$rp" | grep -q 'gyro' \
	&& echo "$rp" | grep -q '"restart_step": \[[^]]*0.0001745' \
	&& ! grep -q "warning: this plant's replay" "$W/fnocmd.err" \
	&& pass "CAN log of a tailed robot: restarted every 10 ms from its quantized hinge angles (step 0.01 deg)" \
	|| fail "CAN log restarts: $rp"

# fish A mid-run: the wheel, the current, the body's pose and rates are set
# from the record, and the near wake, which no port measures, is fitted
sed "s|^  variant:.*|  variant: A|" "$W/fish.yaml" > "$W/fishA.yaml"
"$HIL" simulate "$W/fishA.yaml" --schedule "$FSCHED" --seed 4 --duration 6 --state-rate 1000 \
	--out "$W/fb" 2>/dev/null || fail "simulate fish A form b"
awk -F, 'NR == 1 || $1 >= 3.0' "$W/fb/data.csv" > "$W/fmid.csv"
"$HIL" explain --config "$W/fishA.yaml" --data "$W/fmid.csv" --json --quiet > "$W/fmid.json" 2>/dev/null
"$HIL" explain --config "$W/fishA.yaml" --data "$W/fmid.csv" --json --quiet --no-initial-state \
	> "$W/fmid0.json" 2>/dev/null
rb=$(grep -o '"rms_base": [0-9.e+-]*' "$W/fmid.json" | head -1 | sed 's/.*: //')
rb0=$(grep -o '"rms_base": [0-9.e+-]*' "$W/fmid0.json" | head -1 | sed 's/.*: //')
grep -q '"initial_state": {"enc_counts.Wheel"' "$W/fmid.json" && grep -q '"initial.wake_v_mps"' "$W/fmid.json" \
	&& grep -q '"verdict": "none"' "$W/fmid.json" && awk -v a="$rb" -v b="$rb0" 'BEGIN { exit !(a > 0 && a < 1.3 && b > 5 * a) }' \
	&& pass "fish mid-run start: base residual $rb x noise from the measured and fitted state, $rb0 without; verdict none" \
	|| fail "fish mid-run start: $rb with, $rb0 without; $(grep -o '"verdict": "[a-z]*"' "$W/fmid.json") $(grep -o '"initial_state": {[^}]*}' "$W/fmid.json" | head -c 200)"

# robot C's hinges arriving at their stops: the rates jump within a step, and
# a replay whose impact falls a tick from the record's leaves the whole jump
# in one sample.  This CAN log of a 1 % heavier added mass, with every sample
# compared, was left unexplained (the last tail gyro at 1.27 x its noise, no
# term of the library fitting it); the samples within 2 ms of the base
# model's impacts are left out, and counted.
sed -e "s|^  params:.*|  params: {gyro_noise.sd_radps: 0.0040882, sensor.i_noise_a: 0.0081764, sensor.ar1: 0.2298}|" \
    -e "s|^  variant:.*|  variant: C|; s|^  dbc: \([^ ]*\).*|  dbc: $ROOT/configs/\1|" "$ROOT/configs/fish.yaml" > "$W/fishC.yaml"
printf '0 mode=sine amp=716 nu=4.721\n2.00 mode=burst omega=885 t_on=0.83 t_off=0.92\n' > "$W/fishC.sched"
"$HIL" simulate "$W/fishC.yaml" --schedule "$W/fishC.sched" --seed 3025 --duration 4 --form a \
	--set added_mass.scale=1.010 --out "$W/fc" 2>/dev/null || fail "simulate fish C form a"
"$HIL" explain --config "$W/fishC.yaml" --data "$W/fc" --json > "$W/fc.json" 2> "$W/fc.err"
am=$(grep -o '"added_mass.scale": [0-9.e-]*' "$W/fc.json" | head -1 | sed 's/.*: //')
lo=$(grep -o '"samples_left_out": [0-9]*' "$W/fc.json" | sed 's/.*: //')
ni=$(grep -o '"impacts": [0-9]*' "$W/fc.json" | sed 's/.*: //')
grep -q '"verdict": "effect"' "$W/fc.json" && [ "$(first_effect "$W/fc.json")" = added_mass ] \
	&& awk -v a="$am" -v l="$lo" -v i="$ni" 'BEGIN { exit !(a > 1.00495 && a < 1.01505 && l > 0 && l < 200 && i > 30) }' \
	&& grep -q "left out $lo samples within 0.002 s of the base model's $ni stop impacts" "$W/fc.err" \
	&& pass "robot C's stop impacts: $lo samples next to $ni impacts left out; added mass $am (1.010)" \
	|| fail "robot C's stop impacts: $(grep -o '"verdict": "[a-z]*"' "$W/fc.json") '$(first_effect "$W/fc.json")' $am, left out '$lo' of '$ni' impacts"
fi

if want 3; then
# the passive tail, the classic wrong model here: the rigid-foil model (tail
# locked) on robot D's record, and the reverse, a jammed hinge in the record
# of a robot modelled with a free tail.  The records are hil simulate's
# default data.csv (rows at the wheel command's 200 Hz).
sed -e "s|^  params:.*|  params: {gyro_noise.sd_radps: 0.005, sensor.i_noise_a: 0.01}|; s|^  variant:.*|  variant: D|" \
	-e "s|^  dbc: \([^ ]*\).*|  dbc: $ROOT/configs/\1|" "$ROOT/configs/fish.yaml" > "$W/fishD.yaml"
sed "s|^  params:.*|  params: {gyro_noise.sd_radps: 0.005, sensor.i_noise_a: 0.01, passive_tail.free: 0}|" \
	"$W/fishD.yaml" > "$W/rigid.yaml"
printf '0 mode=spin omega=825\n3.5 mode=rest\n5 mode=spin omega=825\n' > "$W/spin.sched"
free_of() { grep -o '"passive_tail.free": [0-9.e+-]*' "$1" | head -1 | sed 's/.*: //'; }
# tail_case NAME TRUTH_CONFIG MODEL_CONFIG SEED AWK_TEST WHAT: simulate with the
# first, explain with the second, passive_tail must come first with free
# passing the test, and the verdict must be effect
tail_case() {
	"$HIL" simulate "$W/$2.yaml" --schedule "$W/spin.sched" --seed "$4" --duration 8 --out "$W/$1" 2>/dev/null \
		|| fail "simulate $1"
	"$HIL" explain --config "$W/$3.yaml" --data "$W/$1" --json --quiet > "$W/$1.json" 2>/dev/null
	local v
	v=$(free_of "$W/$1.json")
	[ "$(first_effect "$W/$1.json")" = passive_tail ] && grep -q '"verdict": "effect"' "$W/$1.json" \
		&& awk -v v="$v" "BEGIN { exit !($5) }" \
		&& pass "$6: passive_tail named, free = $v, verdict effect" \
		|| fail "$6: '$(first_effect "$W/$1.json")' free '$v' $(grep -o '"verdict": "[a-z]*"' "$W/$1.json")"
}
tail_case tailed fishD rigid 12 "v > 0.99" "rigid-foil model on robot D's record"
tail_case jam rigid fishD 13 "v < 0.01" "jammed hinges in robot D's record"
# the CSV record's restarts: every 10 ms from its noiseless readings, the
# hinge angles among them (exact: step 0), never a gyro (noisy)
rf=$(grep -o '"restart_s": [0-9.e-]*, "restart_from": \[[^]]*\], "restart_step": \[[^]]*\]' "$W/jam.json")
echo "$rf" | grep -q '"restart_s": 0.01,' && echo "$rf" | grep -q '"hinge.tail1"' \
	&& echo "$rf" | grep -q '"hinge.tail2"' && ! echo "$rf" | grep -q 'gyro' \
	&& python3 -c 'import json, sys; r = json.load(open(sys.argv[1]))["replay"]; s = dict(zip(r["restart_from"], r["restart_step"])); sys.exit(not (s["hinge.tail1"] == 0 and s["hinge.tail2"] == 0))' "$W/jam.json" \
	&& pass "tailed robot's CSV record: replay restarted every 10 ms from the exact readings" \
	|| fail "CSV restarts: '$rf'"
# a CAN log of robot D whose added mass is 5 % lower (added_mass.scale 0.95):
# replayed open loop it is 14 x the noise and unexplained; restarted from its
# quantized hinge angles the term is named and fitted
"$HIL" simulate "$W/fishD.yaml" --schedule "$ROOT/controllers/schedules/fish_swim.sched" \
	--set added_mass.scale=0.95 --seed 21 --duration 4 --form a --out "$W/amD" 2>/dev/null \
	|| fail "simulate robot D form a"
"$HIL" explain --config "$W/fishD.yaml" --data "$W/amD" --json --quiet > "$W/amD.json" 2>/dev/null
am=$(sed -n '/"effects"/,/"candidates"/p' "$W/amD.json" | grep -o '"added_mass.scale": [0-9.e-]*' | head -1 | sed 's/.*: //')
[ "$(first_effect "$W/amD.json")" = added_mass ] && grep -q '"verdict": "effect"' "$W/amD.json" \
	&& awk -v a="$am" 'BEGIN { exit !(a > 0.94 && a < 0.96) }' \
	&& pass "robot D's CAN log: added mass fitted $am (0.95) through restarts from quantized hinge angles" \
	|| fail "robot D's CAN log: '$(first_effect "$W/amD.json")' $am $(grep -o '"verdict": "[a-z]*"' "$W/amD.json")"
# the same log as a bench records it.  The bridge wakes on its grid, applies
# the commands that came, steps and sends the new tick's frames, stamped by
# the host 50-550 us after the wake-up; the controller's answer to a sync
# comes 100-200 us after it.  (b) with the log's PlantSync frames; (c) the
# same without them, put on the grid its frames' phases give; (d) a host
# whose wake-ups are late by up to 0.9 ms, and 3 % of them by 1.5-6 ms,
# which skip ticks: no grid to find, the syncs alone place the frames.  Each
# must give the fit on the ticks.
bench_log() {   # bench_log SEED JITTER < can.log
	awk -v seed="$1" -v jit="$2" 'BEGIN { srand(seed); D = 0 }
	{ t = substr($1, 2) + 0; split($3, a, "#"); k = int(t * 1000 + 0.5)
	  if (!(k in L)) { J = jit && rand() < 0.03 ? 0.0015 + 0.0045 * rand() : (jit ? 0.0009 : 0.0005) * rand()
	                   L[k] = D + 0.00005 + J; if (J > 0.001) D += 0.001 * int(J / 0.001 + 1) }
	  if (a[1] == "100" || a[1] == "010") d = S[k] + 0.0001 + 0.0001 * rand()
	  else { d = L[k]; L[k] += 0.00002; if (a[1] == "020") S[k] = d }
	  sub(/^\([^)]*\)/, sprintf("(%.6f)", t + 0.999 + d)); print }' | sort -t'(' -k2 -n
}
mkdir -p "$W/amDb" "$W/amDc" "$W/amDd"
bench_log 5 0 < "$W/amD/can.log" > "$W/amDb/can.log"
grep -v ' 020#' "$W/amDb/can.log" > "$W/amDc/can.log"
bench_log 7 1 < "$W/amD/can.log" > "$W/amDd/can.log"
for v in b c d; do
	"$HIL" explain --config "$W/fishD.yaml" --data "$W/amD$v" --json > "$W/amD$v.json" 2> "$W/amD$v.err"
	eval "am_$v=\$(sed -n '/\"effects\"/,/\"candidates\"/p' \"\$W/amD\$v.json\" | grep -o '\"added_mass.scale\": [0-9.e-]*' | head -1 | sed 's/.*: //')"
done
same_fit() { [ "$(first_effect "$W/amD$1.json")" = added_mass ] && awk -v a="$2" -v b="$am" 'BEGIN { exit !(a > 0.94 && a < 0.96 && (a - b) ^ 2 < 1e-8) }'; }
grep -q "stamps are off the 1000 Hz ticks (a host clock); each frame is put on the tick its 801 PlantSync frames give" "$W/amDb.err" \
	&& grep -q '"stamps": {"placed": "syncs", "syncs": 801, "dropped": 0,' "$W/amDb.json" \
	&& same_fit b "$am_b" \
	&& pass "robot D's log with a host's stamps: each frame on the tick of its syncs, added mass $am_b as on the ticks" \
	|| fail "host stamps with syncs: '$(first_effect "$W/amDb.json")' $am_b (on the ticks $am); $(grep stamps "$W/amDb.err")"
grep -q "latencies over [0-9.]* ms of a tick); each frame the bridge sent and each command is taken at the tick after its stamp" "$W/amDc.err" \
	&& grep -q '"stamps": {"placed": "grid",' "$W/amDc.json" \
	&& same_fit c "$am_c" \
	&& pass "the same without its syncs: put on the grid of its frames' phases, added mass $am_c as on the ticks" \
	|| fail "host stamps without syncs: '$(first_effect "$W/amDc.json")' $am_c (on the ticks $am); $(grep stamps "$W/amDc.err")"
shift_d=$(grep -o 'moved by up to [0-9.]* ms' "$W/amDd.err" | grep -o '[0-9.]*')
awk -v s="$shift_d" 'BEGIN { exit !(s > 10) }' && same_fit d "$am_d" \
	&& pass "late wake-ups and skipped ticks (frames moved by up to $shift_d ms): the syncs place them, added mass $am_d as on the ticks" \
	|| fail "jittery host: '$(first_effect "$W/amDd.json")' $am_d (on the ticks $am); $(grep stamps "$W/amDd.err")"
grep -v ' 020#' "$W/amDd/can.log" > "$W/amDc/can.log"
"$HIL" explain --config "$W/fishD.yaml" --data "$W/amDc" --json > "$W/amDe.json" 2> "$W/amDe.err"
grep -q "warning: the frames' stamps are off the 1000 Hz ticks and their latencies spread over" "$W/amDe.err" \
	&& grep -q '"stamps": {"placed": "rounded",' "$W/amDe.json" \
	&& pass "the jittery log without its syncs: no grid, said as a warning" \
	|| fail "jittery log without syncs: $(grep stamps "$W/amDe.err")"
# rows slower than the commands: hil simulate warns and says so in truth.json,
# hil explain warns and lists the channel in its JSON
"$HIL" simulate "$W/rigid.yaml" --schedule "$W/spin.sched" --seed 13 --duration 3 --state-rate 100 \
	--out "$W/sparse" 2> "$W/sparse_sim.err" || fail "simulate at 100 Hz"
"$HIL" explain --config "$W/rigid.yaml" --data "$W/sparse" --json --quiet > "$W/sparse.json" 2> "$W/sparse.err"
grep -q "warning: --state-rate 100: MotorCmd_Wheel comes every 5 ms" "$W/sparse_sim.err" \
	&& grep -q '"commands_lost": true' "$W/sparse/truth.json" \
	&& grep -q "warning: motor_v.Wheel holds a command every 10 ms, but MotorCmd_Wheel comes every 5 ms" "$W/sparse.err" \
	&& grep -q '"sparse_commands": \[{"channel": "motor_v.Wheel", "message": "MotorCmd_Wheel"' "$W/sparse.json" \
	&& grep -q '"sparse_commands": \[\]' "$W/jam.json" && grep -q '"largest_gain_not_accepted": null' "$W/jam.json" \
	&& pass "rows slower than the wheel commands: said by simulate (truth.json) and explain (JSON)" \
	|| fail "sparse commands: $(cat "$W/sparse_sim.err" "$W/sparse.err" | head -c 600)"
fi

if want 1; then
# a record that starts mid-run: the plant starts from the measured state (the
# base model's diagnosis is what this asks about: --max-terms 0, no search)
awk -F, 'NR == 1 || $1 >= 2.0' "$W/b/data.csv" > "$W/mid.csv"
"$HIL" explain --config "$W/base.yaml" --data "$W/mid.csv" --json --quiet --max-terms 0 > "$W/mid.json" 2>/dev/null
"$HIL" explain --config "$W/base.yaml" --data "$W/mid.csv" --json --quiet --no-initial-state --max-terms 0 \
	> "$W/mid0.json" 2>/dev/null
rb=$(grep -o '"rms_base": [0-9.e+-]*' "$W/mid.json" | head -1 | sed 's/.*: //')
rb0=$(grep -o '"rms_base": [0-9.e+-]*' "$W/mid0.json" | head -1 | sed 's/.*: //')
grep -q '"initial_state": {"enc_counts.L1"' "$W/mid.json" && pass "initial state from the record" \
	|| fail "no initial state in $(grep -o '"initial_state": {[^}]*}' "$W/mid.json" | head -c 200)"
# every reading the record starts from set (the heading, the roll within
# their noise too) and the attitude's start fitted on its readings
# (initial.*): the base model leaves every channel at its noise (the 4 ms
# delay of this record acts on its first seconds, cut off here)
awk -v a="$rb" -v b="$rb0" 'BEGIN { exit !(a > 0 && a < 1.15 && b > 10 * a) }' &&
	grep -q '"verdict": "none"' "$W/mid.json" && grep -q '"att.roll"' "$W/mid.json" \
	&& grep -q '"initial.roll_rad"' "$W/mid.json" && grep -q '"initial.yaw_rad"' "$W/mid.json" \
	&& pass "mid-run start: base residual $rb x noise from the measured state, $rb0 without; verdict none" \
	|| fail "mid-run start: base residual $rb with, $rb0 without the measured state; $(grep -o '"verdict": "[a-z]*"' "$W/mid.json")"
# the replay from a mid-run start follows the plant as it ran: a record with a
# thousandth of the config's noise, cut 1.5 s in, replays at its own noise
# (1.08 x) from the measured state: each crank's rate from the slope of its
# angle's first samples (not from its reading, a count difference over a
# tick: 121 x this noise that way); from the encoder counts alone (a bench
# log), at 59 x it, six hundredths of the config's noise (87 x from the
# reading)
sed -e "s|^  params:.*|  params: {sensor.acc_bias_sd_mps2: 0, sensor.gyro_bias_sd_radps: 0, sensor.acc_noise_mps2: 2e-5, sensor.gyro_noise_radps: 2e-6, sensor.p_noise_pa: 0.02, sensor.att_noise_rad: 3e-6, sensor.i_noise_a: 1e-5}|" \
	"$W/base.yaml" > "$W/quiet.yaml"
"$HIL" simulate "$W/quiet.yaml" --schedule "$SCHED" --seed 5 --duration 4.5 --state-rate 1000 --out "$W/q" \
	2>/dev/null || fail "simulate the quiet record"
awk -F, 'NR == 1 || $1 >= 1.5 - 1e-9' "$W/q/data.csv" > "$W/qmid.csv"
# the same without the crank angles (a bench log's encoder counts only)
awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i !~ /^crank\./) k[++n] = i } NR == 1 || $1 >= 1.5 - 1e-9 {
	s = $k[1]; for (i = 2; i <= n; i++) s = s "," $k[i]; print s }' "$W/q/data.csv" > "$W/qmidc.csv"
"$HIL" explain --config "$W/quiet.yaml" --data "$W/qmid.csv" --json --quiet --max-terms 0 > "$W/qmid.json" 2>/dev/null
"$HIL" explain --config "$W/quiet.yaml" --data "$W/qmidc.csv" --json --quiet --max-terms 0 > "$W/qmidc.json" 2>/dev/null
qworst() { grep -o '"ratio_base": [0-9.e+-]*' "$1" | sed 's/.*: //' | sort -g | tail -1; }
qa=$(qworst "$W/qmid.json"); qc=$(qworst "$W/qmidc.json")
awk -v a="$qa" -v c="$qc" 'BEGIN { exit !(a > 0 && a < 3 && c > 0 && c < 80) }' \
	&& ! grep -q crank "$W/qmidc.csv" && grep -q '"enc_vel.L1"' "$W/qmid.json" \
	&& pass "mid-run replay of a quiet record: worst channel $qa x its noise (a thousandth of the config's), $qc from counts alone" \
	|| fail "mid-run replay of a quiet record: worst channel '$qa', '$qc' from counts alone x its noise (limits 3, 80)"
# --max-terms 0: the diagnosis alone, one simulation, and said so (the whole
# record, which the delay leaves off its noise)
"$HIL" explain --config "$W/base.yaml" --data "$W/b" --json --quiet --max-terms 0 > "$W/mt0.json" 2>/dev/null
grep -q '"simulations": 1,' "$W/mt0.json" && grep -q '"verdict": "unexplained"' "$W/mt0.json" &&
	grep -q 'no term searched for: at most 0 terms' "$W/mt0.json" && grep -q '"candidates": \[\]' "$W/mt0.json" &&
	"$HIL" explain --config "$W/base.yaml" --data "$W/mid.csv" --max-terms 5 > /dev/null 2> "$W/mt.err"
[ $? = 2 ] && grep -q -- "--max-terms: '5': expected a whole number from 0 to 4" "$W/mt.err" \
	&& pass "--max-terms 0: the base model's diagnosis alone, in one simulation; 5 refused" \
	|| fail "--max-terms: $(grep -o '"simulations": [0-9]*' "$W/mt0.json") $(grep -o '"verdict": "[a-z]*"' "$W/mt0.json") $(head -c 300 "$W/mt.err")"
fi

if want 2; then
# a pivot turn from the start: the yaw passes +-180 deg, where the reading
# wraps; the model's reading is compared modulo a turn, so the base residual
# of att.yaw is the delay's and not 360 deg at every crossing
printf '0 f=1 beta_l=60 beta_r=-60\n' > "$W/pivot.sched"
"$HIL" simulate "$W/base.yaml" --schedule "$W/pivot.sched" --set delay.delay_s=0.004 --seed 5 \
	--duration 6 --state-rate 1000 --out "$W/piv" 2>/dev/null || fail "simulate pivot"
"$HIL" explain --config "$W/base.yaml" --data "$W/piv" --json --quiet > "$W/piv.json" 2>/dev/null
yr=$(tr -d '\n' < "$W/piv.json" | grep -o '"port": "att.yaw"[^}]*' | grep -o '"ratio_base": [0-9.e+-]*' \
	| sed 's/.*: //')
d=$(delay_of "$W/piv.json")
awk -v r="$yr" -v d="$d" 'BEGIN { exit !(r > 0 && r < 5 && d > 0.0038 && d < 0.0042) }' \
	&& pass "pivot through +-180 deg: att.yaw base residual $yr x noise, delay $d s" \
	|| fail "pivot through +-180 deg: att.yaw base residual '$yr' x noise, delay '$d' s"
# screening (a record longer than twice --screen, 10 s by default): the same
# record analysed on its first 2 s, the delay that accepted there confirmed
# on the whole record (a local fit, the held-out test on every block); the
# answer as the whole record's own
"$HIL" explain --config "$W/base.yaml" --data "$W/piv" --json --quiet --screen 2 > "$W/pivs.json" 2>/dev/null
ds=$(delay_of "$W/pivs.json")
scr=$(grep -o '"screen": {[^}]*}' "$W/pivs.json")
echo "$scr" | grep -q '"accepted": \["delay"\], "confirmed": 1' && [ "$(first_effect "$W/pivs.json")" = delay ] &&
	grep -q '"verdict": "effect"' "$W/pivs.json" && ! grep -q '"screen"' "$W/piv.json" &&
	awk -v d="$ds" -v w="$d" 'BEGIN { exit !(d > 0.0038 && d < 0.0042 && (d - w) ^ 2 < (0.02 * w) ^ 2) }' \
	&& pass "screened on its first 2 s: delay confirmed on the whole record, $ds s (whole: $d s)" \
	|| fail "screened: '$scr', delay '$ds' s (whole: '$d' s), $(grep -o '"verdict": "[a-z]*"' "$W/pivs.json")"
# a screen that sees nothing (the fins still for the first 2.5 s, so the
# delay acts on nothing there): the whole record is searched as without it
printf '0 f=0 beta_l=0 beta_r=0\n2.5 f=1 beta_l=60 beta_r=-60\n' > "$W/late.sched"
"$HIL" simulate "$W/base.yaml" --schedule "$W/late.sched" --set delay.delay_s=0.004 --seed 5 \
	--duration 5 --state-rate 1000 --out "$W/late" 2>/dev/null || fail "simulate late start"
"$HIL" explain --config "$W/base.yaml" --data "$W/late" --json --quiet --screen 2 > "$W/late.json" 2>/dev/null
dl=$(delay_of "$W/late.json")
scr=$(grep -o '"screen": {[^}]*}' "$W/late.json")
echo "$scr" | grep -q '"accepted": \[\], "confirmed": 0' && [ "$(first_effect "$W/late.json")" = delay ] &&
	awk -v d="$dl" 'BEGIN { exit !(d > 0.0038 && d < 0.0042) }' \
	&& pass "a screen that accepts nothing (fins still in it): the whole record searched, delay $dl s" \
	|| fail "screen of the late start: '$scr', delay '$dl' s, $(grep -o '"verdict": "[a-z]*"' "$W/late.json")"
fi

if want 3; then
# data from another model: robot D's record from the panel fidelity against the
# reduced rigid-foil model.  The passive tail removes most of the error but
# not in every block, so it is not significant; the verdict is unexplained and
# says which term came closest.
sed "s|^  params:.*|  params: {gyro_noise.sd_radps: 0.005, sensor.i_noise_a: 0.01}|; s|^  variant:.*|  variant: D|; s|^  fidelity:.*|  fidelity: panel|" \
	"$ROOT/configs/fish.yaml" | sed "s|^  dbc: \([^ ]*\).*|  dbc: $ROOT/configs/\1|" > "$W/fishDp.yaml"
sed "s|^  fidelity:.*|  fidelity: reduced|; s|^  params:.*|  params: {gyro_noise.sd_radps: 0.005, sensor.i_noise_a: 0.01, passive_tail.free: 0}|" \
	"$W/fishDp.yaml" > "$W/rigidr.yaml"
printf '0 mode=spin omega=825\n3.5 mode=rest\n5 mode=spin omega=825\n' > "$W/spin1.sched"
"$HIL" simulate "$W/fishDp.yaml" --schedule "$W/spin1.sched" --seed 12 --duration 8 --out "$W/panelD" 2>/dev/null \
	|| fail "simulate fish D, panel fidelity"
"$HIL" explain --config "$W/rigidr.yaml" --data "$W/panelD" --json --quiet > "$W/panelD.json" 2> "$W/panelD.err"
g=$(grep -o '"largest_gain_not_accepted": {"name": "passive_tail", "round": [0-9], "heldout_gain": [0-9.e+-]*' \
	"$W/panelD.json" | sed 's/.*: //')
grep -q '"verdict": "unexplained"' "$W/panelD.json" && awk -v g="$g" 'BEGIN { exit !(g > 0.5) }' \
	&& grep -q "note: the largest held-out gain, passive_tail's" "$W/panelD.err" \
	&& pass "panel-fidelity record, rigid-foil model: unexplained, passive_tail closest (held-out gain $g)" \
	|| fail "panel record: $(grep -o '"verdict": "[a-z]*"' "$W/panelD.json") gain '$g'; $(grep -o '"largest_gain_not_accepted": [^}]*' "$W/panelD.json")"
fi

if want 1; then
# bad input
printf 't [s],imu_f.x [m/s^2],motor_v.L1 [V]\n0,0,0\n0.001,abc,0\n' > "$W/bad.csv"
"$HIL" explain --config "$W/base.yaml" --data "$W/bad.csv" > /dev/null 2> "$W/bad.err"
rc=$?
[ $rc -eq 2 ] && grep -q "bad.csv:3" "$W/bad.err" && pass "a bad number: exit 2 naming bad.csv:3" \
	|| fail "bad number: exit $rc, '$(cat "$W/bad.err")'"
"$HIL" explain --config "$W/base.yaml" > /dev/null 2> "$W/miss.err"
rc=$?
[ $rc -eq 2 ] && grep -q -- "--data" "$W/miss.err" && pass "no --data: exit 2" || fail "no --data: exit $rc"
printf 't [s],motor_v.L1 [V]\n0,0\n0.001,1\n0.002,1\n' > "$W/nochan.csv"
"$HIL" explain --config "$W/base.yaml" --data "$W/nochan.csv" > /dev/null 2> "$W/nochan.err"
rc=$?
[ $rc -eq 2 ] && grep -q "no measured output" "$W/nochan.err" && pass "no weighed channel: exit 2, why" \
	|| fail "no channel: exit $rc, '$(cat "$W/nochan.err")'"
"$HIL" explain --config "$W/base.yaml" --data "$W/b" --blocks 7 > /dev/null 2> "$W/blk.err"
[ $? -eq 2 ] && grep -q -- "--blocks" "$W/blk.err" && pass "--blocks 7 refused" || fail "--blocks 7 accepted"
# a record whose stamps no clock gives (a 3-line CSV over 2.3e15 s wrapped
# the replay's table size), and one too long to replay, refused before any
# allocation with where and why
printf 't [s],imu_f.x [m/s^2],motor_v.L1 [V]\n0,0,0\n1e15,0,0\n2.3e15,0,0\n' > "$W/huge.csv"
"$HIL" explain --config "$W/base.yaml" --data "$W/huge.csv" > /dev/null 2> "$W/huge.err"
rc=$?
[ $rc -eq 2 ] && grep -q "huge.csv:3:1: error: t: 1e+15 s is past" "$W/huge.err" &&
	pass "a stamp of 1e15 s: exit 2 naming huge.csv:3:1" || fail "a stamp of 1e15 s: exit $rc, '$(cat "$W/huge.err")'"
printf 't [s],imu_f.x [m/s^2],motor_v.L1 [V]\n0,0,0\n1e9,0,0\n2e9,0,0\n' > "$W/long.csv"
"$HIL" explain --config "$W/base.yaml" --data "$W/long.csv" > /dev/null 2> "$W/long.err"
rc=$?
[ $rc -eq 2 ] && grep -q "the record spans 2e+09 s .* more than a replay takes" "$W/long.err" &&
	pass "a record of 2e9 s: exit 2, its span named" || fail "a record of 2e9 s: exit $rc, '$(cat "$W/long.err")'"
fi

if want 4; then
# what a term may not do, and what it must reach (hil/explain/README.md, steps 4, 7, 8)
pv() { tr -d '\n' < "$1" | grep -o "\"$2\": [0-9.e+-]*" | head -1 | sed 's/.*: //'; }
# a film's slack width off its default: the width does nothing while the gain
# is 0, so the term is scored on its gain alone; once the gain moves the
# width matters, and the term is fitted again with it: both within 10 %
printf '0 f=1.15 beta_l=6 beta_r=6\n2.00 beta_l=21 beta_r=-9\n' > "$W/slack.sched"
"$HIL" simulate "$W/base.yaml" --schedule "$W/slack.sched" --seed 1007 --duration 4 \
	--set film_slack.gain=0.3 --set film_slack.beta_rad=0.6 --out "$W/slack" 2>/dev/null || fail "simulate slack"
"$HIL" explain --config "$W/base.yaml" --data "$W/slack" --json --quiet > "$W/slack.json" 2>/dev/null
g=$(pv "$W/slack.json" film_slack.gain)
bw=$(pv "$W/slack.json" film_slack.beta_rad)
grep -q '"verdict": "effect"' "$W/slack.json" && [ "$(first_effect "$W/slack.json")" = film_slack ] &&
	awk -v g="$g" -v b="$bw" 'BEGIN { exit !(g > 0.27 && g < 0.33 && b > 0.54 && b < 0.66) }' \
	&& pass "film slack, width 0.6 rad: the width fitted once the gain moved, gain $g (0.3), width $bw rad (0.6)" \
	|| fail "film slack width: gain '$g', width '$bw', $(grep -o '"verdict": "[a-z]*"' "$W/slack.json")"
# an accelerometer bias (-0.077 m/s^2 on x, 2.9 x the noise): the buoyancy
# and the added mass would each take a share of imu_f.x's misfit but carry
# att.pitch from its noise past its limit: refused as trades, and the bias
# named.  The effect lists every channel before and after it.
sed "s|^  params:.*|  params: {sensor.acc_bias_sd_mps2: 0, sensor.gyro_bias_sd_radps: 0, sensor.acc_noise_mps2: 0.02676, sensor.gyro_noise_radps: 0.002676, sensor.p_noise_pa: 26.76, sensor.att_noise_rad: 0.0040141, sensor.i_noise_a: 0.01338, sensor.ar1: 0.4750}|" \
	"$W/base.yaml" > "$W/bias.yaml"
printf '0 f=0.854 beta_l=49.5 beta_r=49.5 psi_m=0.0 psi_b=104\n2.00 beta_l=50.9 beta_r=48.1\n' > "$W/bias.sched"
"$HIL" simulate "$W/bias.yaml" --schedule "$W/bias.sched" --seed 1006 --duration 4 \
	--set sensor_bias.acc_x_mps2=-0.076874 --out "$W/bias" 2>/dev/null || fail "simulate bias"
"$HIL" explain --config "$W/bias.yaml" --data "$W/bias" --json --quiet > "$W/bias.json" 2>/dev/null
tr=$(python3 - "$W/bias.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
c = [c for c in d['candidates'] if c['round'] == 1 and c['name'] == 'buoyancy'][0]
e = d['effects'][0] if d['effects'] else {'name': '', 'channels': []}
ok = (d['verdict'] == 'effect' and e['name'] == 'sensor_bias' and c.get('refused') == 'trades'
      and not c['accepted'] and c['note'].startswith('refused: it helps imu_f.x ') and ' but takes att.pitch ' in c['note']
      and len(e['channels']) == d['channels_weighed'])
print(('ok ' if ok else 'bad ') + c.get('note', 'no note') + ' / ' + d['verdict'] + ' ' + e['name'])
PY
)
[ "${tr%% *}" = ok ] \
	&& pass "a term that trades one channel for another is refused and says which (${tr#ok refused: }); the bias named, every channel listed" \
	|| fail "trade: $tr"
# a fish whose wake relaxes in 50 ms: inside the range a fit searches, but no
# wake's (the plant's own takes 3.2 s; plausible from 0.1 s): the fit that
# explained it with 0.0497 s is refused, and the verdict says so
sed -e "s|^  params:.*|  params: {gyro_noise.sd_radps: 0.005, sensor.i_noise_a: 0.01}|" -e "s|^  variant:.*|  variant: A|" \
    -e "s|^  dbc: \([^ ]*\).*|  dbc: $ROOT/configs/\1|" "$ROOT/configs/fish.yaml" > "$W/fishW.yaml"
printf '0 mode=sine amp=777 nu=7.851\n2.00 mode=burst omega=666 t_on=0.86 t_off=0.51\n' > "$W/wk.sched"
"$HIL" simulate "$W/fishW.yaml" --schedule "$W/wk.sched" --seed 1010 --duration 4 \
	--set wake_memory.tau_s=0.05 --set wake_memory.entrain=0.5 --out "$W/wk" 2>/dev/null || fail "simulate wake"
"$HIL" explain --config "$W/fishW.yaml" --data "$W/wk" --json --quiet > "$W/wk.json" 2>/dev/null
grep -q '"verdict": "unexplained"' "$W/wk.json" && grep -q '"refused": "implausible"' "$W/wk.json" &&
	grep -q '"reason": "[^"]*wake_memory would remove [0-9]* % of the error but was refused: a fitted value past its plausible range' "$W/wk.json" \
	&& pass "a fit past its plausible range (a wake memory of 0.05 s) is refused: unexplained, and the reason names it" \
	|| fail "implausible wake: $(grep -o '"verdict": "[a-z]*", "reason": "[^"]*"' "$W/wk.json")"
# two effects on the one gyro (hil/explain/README.md, step 8, pairs): an added
# mass 25 % up and a gyro bias of 0.03 rad/s each take a share of the other
# when fitted alone (held-out gains 0.56 and 0.41 at p 0.010 and 0.025: not
# significant), so without pairs the record is unexplained; fitted jointly,
# both are named, each within 5 %, each effect fitted_with the other
sed -e "s|^  params:.*|  params: {gyro_noise.sd_radps: 0.0074, sensor.i_noise_a: 0.0149, sensor.ar1: 0.37}|" \
    -e "s|^  variant:.*|  variant: A|" -e "s|^  dbc: \([^ ]*\).*|  dbc: $ROOT/configs/\1|" "$ROOT/configs/fish.yaml" > "$W/fishP.yaml"
printf '0 mode=sine amp=887 nu=5.793\n2.00 mode=burst omega=656 t_on=0.45 t_off=0.32\n' > "$W/pair.sched"
"$HIL" simulate "$W/fishP.yaml" --schedule "$W/pair.sched" --seed 1011 --duration 4 \
	--set added_mass.scale=1.25 --set gyro_bias.body_radps=0.03 --out "$W/pr" 2>/dev/null || fail "simulate pair"
"$HIL" explain --config "$W/fishP.yaml" --data "$W/pr" --json --quiet > "$W/pr.json" 2>/dev/null
"$HIL" explain --config "$W/fishP.yaml" --data "$W/pr" --json --quiet --no-pairs > "$W/pr0.json" 2>/dev/null
pr=$(python3 - "$W/pr.json" "$W/pr0.json" <<'PY'
import json, sys
d, d0 = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
e = {x['name']: x for x in d['effects']}
am = e.get('added_mass', {}).get('params', {}).get('added_mass.scale', 0)
gb = e.get('gyro_bias', {}).get('params', {}).get('gyro_bias.body_radps', 0)
pair = [c for c in d['candidates'] if c.get('pair') and c['accepted']]
ok = (d['verdict'] == 'effect' and len(e) == 2 and abs(am / 1.25 - 1) < 0.05 and abs(gb / 0.03 - 1) < 0.05
      and e['added_mass'].get('fitted_with') == 'gyro_bias' and e['gyro_bias'].get('fitted_with') == 'added_mass'
      and len(pair) == 1 and pair[0]['name'] in ('added_mass+gyro_bias', 'gyro_bias+added_mass')
      and d.get('pair_search', {}).get('taken') is True
      and d0['verdict'] == 'unexplained' and not any(c.get('pair') for c in d0['candidates']))
print(('ok ' if ok else 'bad ') + f"added mass {am:.4g}, bias {gb:.4g}; without pairs {d0['verdict']}")
PY
)
[ "${pr%% *}" = ok ] \
	&& pass "two effects on one gyro, neither significant alone: fitted as a pair, ${pr#ok }" \
	|| fail "pair: $pr"
# a centre of buoyancy 25 mm aft (in the +-30 mm range, 200+ x the noise):
# from the neutral the fit stopped at a fifth of it; the coarse scan of the
# range starts it where it is
printf '0 f=1.08 beta_l=59 beta_r=59\n2.00 beta_l=70 beta_r=48\n' > "$W/cb.sched"
"$HIL" simulate "$W/base.yaml" --schedule "$W/cb.sched" --seed 1002 --duration 4 \
	--set buoyancy.cb_x_m=0.025 --out "$W/cb" 2>/dev/null || fail "simulate cb"
"$HIL" explain --config "$W/base.yaml" --data "$W/cb" --json --quiet > "$W/cb.json" 2>/dev/null
x=$(pv "$W/cb.json" buoyancy.cb_x_m)
grep -q '"verdict": "effect"' "$W/cb.json" && [ "$(first_effect "$W/cb.json")" = buoyancy ] &&
	awk -v x="$x" 'BEGIN { exit !(x > 0.0225 && x < 0.0275) }' \
	&& pass "a large effect (cb_x 25 mm, far above the noise): reached by the coarse scan, $x m" \
	|| fail "large cb_x: '$x', $(grep -o '"verdict": "[a-z]*"' "$W/cb.json") $(grep -o '"reason": "[^"]*"' "$W/cb.json")"
fi

[ $fails -eq 0 ] && { echo "all passed"; exit 0; }
echo "$fails failed"
exit 1
