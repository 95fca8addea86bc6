#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
#
# Checks tools/vcan-sandbox: exit status, vcan and lo up, working directory, relative
# command paths, environment, stdout/stderr kept apart, timeout kill, CAN frames from
# cansend/cangen reaching candump, isolation of parallel runs, bad options.
#
# Usage: test_sandbox.sh [PATH/TO/vcan-sandbox]
# Prints one line per check and "N passed, N failed"; exits 1 if any check failed.

# shellcheck disable=SC2016 # the single-quoted scripts are expanded inside the sandbox
set -u -o pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
sandbox=${1:-$here/../../tools/vcan-sandbox}
sandbox=$(realpath -e -- "$sandbox") || { echo "FAIL: no sandbox at '${1:-}'"; exit 1; }

passed=0
failed=0
tmp=$(mktemp -d "${TMPDIR:-/tmp}/test_sandbox.XXXXXX") || exit 1
trap 'rm -rf -- "$tmp"' EXIT
cd "$tmp" || exit 1

pass() { printf 'ok   %s\n' "$1"; passed=$((passed + 1)); }

# fail NAME WHY: also shows what the last run printed.
fail() {
	printf 'FAIL %s: %s\n' "$1" "$2"
	[[ -s $tmp/out ]] && sed 's/^/     stdout| /' "$tmp/out" | head -n 20
	[[ -s $tmp/err ]] && sed 's/^/     stderr| /' "$tmp/err" | head -n 20
	failed=$((failed + 1))
}

# sb ARGS...: runs the sandbox, stdout to $tmp/out, stderr to $tmp/err, status in rc.
sb() {
	"$sandbox" "$@" >"$tmp/out" 2>"$tmp/err" </dev/null
	rc=$?
}

# expect_rc NAME WANT: checks the last run's status.
expect_rc() {
	if ((rc == $2)); then pass "$1"; else fail "$1" "exit status $rc, want $2"; fi
}

check_prerequisites() {
	sb -- true
	if ((rc == 3)); then
		fail "prerequisites" "the sandbox cannot run here (exit 3); the other checks need it"
		printf '%s passed, %s failed\n' "$passed" "$failed"
		exit 1
	fi
	expect_rc "runs 'true'" 0
}

check_exit_status() {
	sb -- sh -c 'exit 7'
	expect_rc "exit status 7 passed through" 7
	sb -- sh -c 'kill -TERM $$'
	expect_rc "death by SIGTERM gives 143" 143
	sb -- ./no-such-command
	expect_rc "missing command gives 127" 127
}

check_interfaces() {
	local name=vcan0..vcan2 up
	sb --vcan 3 -- ip -o link show
	up=$(grep -cE '^[0-9]+: vcan[0-2]: <[^>]*\bUP\b' "$tmp/out")
	if ((rc == 0 && up == 3)); then pass "$name up"; else fail "$name up" "$up of 3 up, rc $rc"; fi
	if ((rc == 0)) && grep -qE '^[0-9]+: lo: <[^>]*MULTICAST[^>]*\bUP\b' "$tmp/out"; then
		pass "lo up and multicast"
	else
		fail "lo up and multicast" "no UP,MULTICAST lo (rc $rc)"
	fi
	if grep -qE '^[0-9]+: vcan3:' "$tmp/out"; then fail "--vcan 3 makes 3" "vcan3 exists"
	else pass "--vcan 3 makes 3"; fi
	sb -- sh -c 'ip -o link show vcan0 && test -d /sys/class/net/vcan0 && test -r /proc/self/stat'
	expect_rc "default vcan0, /proc and /sys mounted" 0
}

check_cwd_and_paths() {
	mkdir -p "$tmp/dir with space/bin"
	printf '#!/bin/sh\npwd\necho "args:$#:$1"\n' >"$tmp/dir with space/bin/prog"
	chmod +x "$tmp/dir with space/bin/prog"
	(cd "$tmp/dir with space" && sb -- bin/prog "a b")
	if ((rc == 0)) && [[ $(<"$tmp/out") == "$tmp/dir with space"$'\n'"args:1:a b" ]]; then
		pass "current directory and relative command path"
	else
		fail "current directory and relative command path" "rc $rc"
	fi
}

check_environment() {
	local want=$'two\nlines "and" $dollar `tick` \\back'
	SANDBOX_TEST_VAR=$want sb -- sh -c 'printf "%s" "$SANDBOX_TEST_VAR"'
	if ((rc == 0)) && [[ $(<"$tmp/out") == "$want" ]]; then
		pass "environment passed through"
	else
		fail "environment passed through" "variable came back different (rc $rc)"
	fi
	sb -- sh -c 'test "$HOME" = "'"$HOME"'" && test "$PATH" = "'"$PATH"'"'
	expect_rc "HOME and PATH passed through" 0
}

check_streams() {
	sb -- sh -c 'echo to-stdout; echo to-stderr >&2; printf "no newline"'
	if ((rc == 0)) && [[ $(<"$tmp/out") == $'to-stdout\nno newline' && \
		$(grep -v '^vcan-sandbox:' "$tmp/err") == to-stderr ]]; then
		pass "stdout and stderr kept apart, no CR added"
	else
		fail "stdout and stderr kept apart, no CR added" "rc $rc"
	fi
	sb -- sh -c 'head -c 300000 /dev/zero | tr "\0" x; echo'
	if [[ $(wc -c <"$tmp/out") -eq 300001 ]]; then pass "300 kB of stdout intact"
	else fail "300 kB of stdout intact" "got $(wc -c <"$tmp/out") bytes"; fi
}

check_timeout() {
	local t0=$SECONDS
	sb --timeout 2 -- sh -c 'echo started; sleep 60; echo not-reached'
	if ((rc == 124 && SECONDS - t0 < 30)) && grep -q 'timed out' "$tmp/err" &&
		[[ $(<"$tmp/out") == started ]]; then
		pass "timeout kills and reports (124)"
	else
		fail "timeout kills and reports (124)" "rc $rc after $((SECONDS - t0)) s"
	fi
	t0=$SECONDS
	sb --timeout 2 -- sh -c 'trap "" TERM; sleep 60'
	if ((rc == 124 && SECONDS - t0 < 30)); then pass "timeout kills a SIGTERM-proof command"
	else fail "timeout kills a SIGTERM-proof command" "rc $rc after $((SECONDS - t0)) s"; fi
}

check_frames() {
	sb -- sh -c 'candump -n 1 vcan0 & sleep 1; cansend vcan0 123#DEADBEEF; wait'
	if ((rc == 0)) && grep -qE 'vcan0 +123 +\[4\] +DE AD BE EF' "$tmp/out"; then
		pass "cansend frame seen by candump"
	else
		fail "cansend frame seen by candump" "rc $rc"
	fi
	sb --vcan 2 -- sh -c 'candump -n 100 vcan1 >frames & sleep 1; cangen -n 100 -g 1 vcan1
		wait; wc -l <frames; rm -f frames'
	if ((rc == 0)) && [[ $(tr -d ' ' <"$tmp/out") == 100 ]]; then
		pass "100 cangen frames on vcan1 all captured"
	else
		fail "100 cangen frames on vcan1 all captured" "rc $rc"
	fi
}

# Three runs at once, each sending its own CAN id: each must see only its own.
check_parallel() {
	local i ok=0 pids=()
	for i in 1 2 3; do
		"$sandbox" -- sh -c "candump -n 20 vcan0 & sleep 1; cangen -n 20 -g 2 -I 00$i vcan0
			wait" >"$tmp/par$i" 2>&1 </dev/null &
		pids+=($!)
	done
	for i in 1 2 3; do
		wait "${pids[i - 1]}" &&
			[[ $(awk '{ print $2 }' "$tmp/par$i" | sort | uniq -c | tr -s ' ') == " 20 00$i" ]] &&
			ok=$((ok + 1))
	done
	if ((ok == 3)); then pass "3 parallel sandboxes, isolated"
	else fail "3 parallel sandboxes, isolated" "$ok of 3 saw exactly their own 20 frames"; fi
}

# Inside UML the kernel has vcan, so a nested run takes the host path (netns).
check_host_path() {
	sb -- "$sandbox" --vcan 2 -- sh -c 'ip -o link show vcan1 >/dev/null && exit 9'
	expect_rc "host path (nested run, new network namespace)" 9
}

check_usage() {
	sb --no-such-option -- true
	if ((rc == 2)) && grep -q Usage "$tmp/err"; then pass "bad option: usage, exit 2"
	else fail "bad option: usage, exit 2" "rc $rc"; fi
	sb --vcan many -- true
	expect_rc "bad --vcan value: exit 2" 2
	sb --timeout 5
	expect_rc "no command: exit 2" 2
	sb --help
	if ((rc == 0)) && grep -q 'Exit status' "$tmp/out"; then pass "--help"
	else fail "--help" "rc $rc"; fi
	VCAN_SANDBOX_UML=/nonexistent/linux.uml sb --mode uml -- true
	if ((rc == 3)) && grep -q 'apt-get install user-mode-linux' "$tmp/err"; then
		pass "missing UML: install hint, exit 3"
	else
		fail "missing UML: install hint, exit 3" "rc $rc"
	fi
}

check_prerequisites
check_exit_status
check_interfaces
check_cwd_and_paths
check_environment
check_streams
check_timeout
check_frames
check_parallel
check_host_path
check_usage
printf '%s passed, %s failed\n' "$passed" "$failed"
((failed == 0))
