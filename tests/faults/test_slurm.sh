#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
#
# hil campaign on a Slurm cluster: a single-node cluster of Debian's
# slurmctld, slurmd and munge, started here inside a network namespace of
# its own (unshare -n: its ports and its munge socket are this test's, the
# host's services are never touched) and stopped after.  The 20-run
# campaign goes in through `hil campaign slurm` (an sbatch job array of 4
# tasks of 5 runs), and its collected report is the one `--jobs 2` gives,
# byte for byte.
#
# usage: test_slurm.sh HIL SOURCE_ROOT   (as root; re-runs itself in the namespace)
set -u
HIL=$1
ROOT=$2
if [ "${HIL_SLURM_NS:-}" != 1 ]; then
	for b in slurmctld slurmd sbatch munged unshare; do
		command -v $b > /dev/null || { echo "FAIL $b is not installed (tools/setup-debian installs it)"; exit 1; }
	done
	[ "$(id -u)" = 0 ] || { echo "FAIL the test cluster needs root (a network namespace)"; exit 1; }
	HIL_SLURM_NS=1 exec unshare -n "$0" "$@"
fi
W=$(mktemp -d)
fails=0
pass() { echo "ok   $*"; }
fail() { echo "FAIL $*"; fails=$((fails + 1)); }
stop() {
	for p in slurmd slurmctld munged; do
		[ -f "$W/$p.pid" ] && kill "$(cat "$W/$p.pid")" 2> /dev/null
	done
	sleep 0.5
	for p in slurmd slurmctld munged; do
		[ -f "$W/$p.pid" ] && kill -9 "$(cat "$W/$p.pid")" 2> /dev/null
	done
	rm -rf "$W"
}
trap stop EXIT
# the namespace has only lo; glibc's getaddrinfo (AI_ADDRCONFIG) wants an
# address that is not a loopback one before it gives the daemons theirs
ip link set lo up && ip addr add 10.254.0.1/32 dev lo || { echo "FAIL no network namespace set-up"; exit 1; }
mkdir -p "$W/state" "$W/spool" "$W/log"
dd if=/dev/urandom of="$W/munge.key" bs=1024 count=1 status=none && chmod 400 "$W/munge.key"
munged --force --key-file="$W/munge.key" --socket="$W/munge.sock" --pid-file="$W/munged.pid" \
	--log-file="$W/log/munge.log" --seed-file="$W/munge.seed" || { echo "FAIL munged: $(tail -3 "$W/log/munge.log")"; exit 1; }
cat > "$W/slurm.conf" << C
ClusterName=hiltest
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=16817
SlurmdPort=16818
AuthType=auth/munge
AuthInfo=socket=$W/munge.sock
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$W/state
SlurmdSpoolDir=$W/spool
SlurmctldPidFile=$W/slurmctld.pid
SlurmdPidFile=$W/slurmd.pid
SlurmctldLogFile=$W/log/slurmctld.log
SlurmdLogFile=$W/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=localhost Default=YES MaxTime=INFINITE State=UP
C
export SLURM_CONF=$W/slurm.conf
slurmctld -i -f "$SLURM_CONF"
slurmd -N localhost -f "$SLURM_CONF"
for _ in $(seq 1 150); do sinfo -h -o %T 2> /dev/null | grep -q idle && break; sleep 0.2; done
if sinfo -h -o %T 2> /dev/null | grep -q idle; then
	pass "a single-node Slurm cluster in a network namespace: $(sinfo -h -o '%P %D node %T' | head -1)"
else
	fail "the cluster did not come up: $(tail -3 "$W/log/slurmctld.log") $(tail -3 "$W/log/slurmd.log")"
	exit 1
fi

C=$ROOT/tests/faults/campaign
"$HIL" campaign run "$C/c20.yaml" --jobs 2 --out "$W/local" > "$W/local.txt" 2>&1 || fail "the local run: $(tail -3 "$W/local.txt")"
job=$("$HIL" campaign slurm "$C/c20.yaml" --out "$W/cluster" --chunk 5 --partition test 2> "$W/slurm.err" | tail -1)
if ! [[ $job =~ ^[0-9]+$ ]]; then
	fail "hil campaign slurm did not submit: '$job' $(cat "$W/slurm.err")"
	exit 1
fi
grep -q '^#SBATCH --array=0-3$' "$W/cluster/campaign.sbatch" && pass "hil campaign slurm: job $job, an array of 4 tasks of 5 runs" ||
	fail "the sbatch script: $(cat "$W/cluster/campaign.sbatch")"
for _ in $(seq 1 1500); do
	[ -z "$(squeue -h -j "$job" 2> /dev/null)" ] && break
	sleep 0.2
done
[ -z "$(squeue -h -j "$job" 2> /dev/null)" ] || fail "job $job still queued after 300 s: $(squeue)"
"$HIL" campaign collect "$W/cluster" > "$W/collect.txt" 2>&1
rc=$?
if [ $rc = 0 ] && cmp -s "$W/local/report.json" "$W/cluster/report.json"; then
	pass "the cluster's 20 runs collected: the same report as --jobs 2, byte for byte"
else
	fail "collect (exit $rc): $(head -3 "$W/collect.txt"); $(diff "$W/local/report.json" "$W/cluster/report.json" | head -6); $(cat "$W"/cluster/slurm/*.out 2> /dev/null | tail -5)"
fi
echo "hil campaign on Slurm: $fails failure(s)"
[ "$fails" = 0 ]
