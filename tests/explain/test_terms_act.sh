#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Every extension term changes its robot's record, or hil simulate refuses it:
# for each robot config and each parameter of each term (hil run --params),
# a 3 s simulation with the parameter at a mid-range value (or near either
# end, where the middle is the config's own value or past what the run
# reaches) against the same one without: the data differ, or the simulation
# exits 2 saying the term cannot act (and leaves no truth.json, so no test
# takes it for a known answer).  The fish's wheel is driven by voltage in
# configs/fish.yaml, so its rotor_speed_error must be refused.
# usage: test_terms_act.sh HIL SOURCE_ROOT
set -u
HIL=$1
ROOT=$2
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
fails=0 acted=0 refused=""
for robot in manta fish; do
	cfg=$ROOT/configs/$robot.yaml
	"$HIL" simulate "$cfg" --duration 3 --out "$W/$robot-none" 2> /dev/null || { echo "FAIL $robot: the neutral run"; fails=$((fails + 1)); }
	while read -r name lo hi neutral; do
		# mid-range, then near each end (the config's own value may be the
		# middle: the fish's added mass scale is 1)
		got=refused
		for f in 0.5 0.1 0.9; do
			v=$(python3 -c "lo, hi, n = $lo, $hi, $neutral
v = lo + $f * (hi - lo)
print(f'{lo + 0.75 * (hi - lo) if abs(v - n) < 1e-12 else v:.6g}')")
			"$HIL" simulate "$cfg" --duration 3 --set "$name=$v" --out "$W/$robot-$name" > /dev/null 2> "$W/err"
			rc=$?
			if [ $rc = 0 ] && ! cmp -s "$W/$robot-none/data.csv" "$W/$robot-$name/data.csv"; then
				got=acted
				break
			elif [ $rc = 2 ] && grep -q "cannot act" "$W/err" && [ ! -e "$W/$robot-$name/truth.json" ]; then
				continue
			elif [ $rc = 0 ] && grep -q "past anything this run reaches" "$W/err"; then
				continue   # it acts at its range's end, not at this value
			else
				echo "FAIL $robot $name=$v: exit $rc, the record $(cmp -s "$W/$robot-none/data.csv" "$W/$robot-$name/data.csv" && echo unchanged || echo changed): $(tail -2 "$W/err")"
				fails=$((fails + 1))
				got=bad
				break
			fi
		done
		[ $got = acted ] && acted=$((acted + 1))
		[ $got = refused ] && refused="$refused $robot:$name"
	done < <("$HIL" run --params "$robot" | awk '$1 ~ /\./ && $2 ~ /^\[/ {
		for (i = 1; i <= NF; i++) { if ($i == "neutral") n = $(i + 1); if ($i == "range") r = $(i + 1) }
		split(r, a, "\\.\\."); sub(/,$/, "", a[2]); print $1, a[1], a[2], n }')
done
echo "terms that act: $acted; refused where they cannot:${refused:- none}"
# refused at every value: the fish's wheel speed error (its wheel is driven
# by voltage), and the film slack's width while its gain is at its neutral 0
# (the width of a loss that is not there)
[ "$refused" = " manta:film_slack.beta_rad fish:rotor_speed_error.frac" ] ||
	{ echo "FAIL refused: '$refused', want manta:film_slack.beta_rad fish:rotor_speed_error.frac"; fails=$((fails + 1)); }
[ $acted -ge 27 ] || { echo "FAIL only $acted term parameters act"; fails=$((fails + 1)); }
echo "terms act: $fails failure(s)"
[ $fails = 0 ]
