#!/bin/sh
# A real one-node Slurm cluster on this machine, running the array job of
# docs/distributed.md ("Slurm"):
#   1. starts munged, slurmctld and slurmd as root, every file in a scratch
#      folder (configuration, state, spool, logs, sockets), ports 16817/16818;
#   2. submits the docs' array script with 3 shards of an experiment and the
#      dependent merge job (--dependency=afterok);
#   3. while shard 2 is running and has written some rows, requeues it
#      (`scontrol requeue`: the task is killed mid-run, as on a preempted or
#      failed node) so that it runs again with --resume;
#   4. checks that the merged database holds every row once and equals one
#      uninterrupted run of the same experiment (timing columns aside), and
#      that the merge job waited for the requeued task;
#   5. stops the daemons and removes the folder (also on failure).
# Usage: slurm_test.sh FORESIGHT EXPERIMENT [SCRATCH]
# Exit 0 passed, 1 failed, 77 skipped (not root, Slurm/munge not installed:
# tests/packages.txt lists them; or no cgroup filesystem, see below).
set -eu
FORESIGHT=$(readlink -f "$1")
EXP=$(readlink -f "$2")
D=${3:-$(mktemp -d /tmp/foresight-slurm.XXXXXX)}
mkdir -p "$D"
D=$(readlink -f "$D")

skip() { echo "slurm_test: SKIP: $*"; exit 77; }
[ "$(id -u)" = 0 ] || skip "needs root (slurmd runs jobs as their user)"
for c in munged slurmctld slurmd sbatch squeue scontrol sacct; do
  command -v "$c" >/dev/null 2>&1 || [ "$c" = sacct ] || skip "$c not found (apt-get install munge slurmctld slurmd slurm-client)"
done
command -v python3 >/dev/null 2>&1 || skip "python3 not found"
# slurmd 22.05 starts its cgroup plugin whatever slurm.conf says (Debian 12's
# Slurm cannot disable it), and that needs a cgroup filesystem mounted at
# /sys/fs/cgroup: a chroot that mounts only /proc has none.
awk '$2 == "/sys/fs/cgroup" { found = 1 } END { exit !found }' /proc/mounts 2>/dev/null ||
  skip "no cgroup filesystem at /sys/fs/cgroup, which slurmd needs (a chroot without /sys?)"

say() { echo "slurm_test: $*"; }
fail() {
  echo "slurm_test: FAIL: $*"
  for f in "$D"/slurmctld.log "$D"/slurmd.log "$D"/out/*.out; do
    [ -f "$f" ] && { echo "--- $f (last lines)"; tail -n 15 "$f"; }
  done
  exit 1
}

stop_daemons() {
  for p in slurmd slurmctld munged; do
    if [ -f "$D/$p.pid" ]; then kill "$(cat "$D/$p.pid")" 2>/dev/null || true; fi
  done
  # Give them a moment, then make sure nothing of ours is left.
  sleep 1
  for p in slurmd slurmctld munged; do
    if [ -f "$D/$p.pid" ]; then kill -9 "$(cat "$D/$p.pid")" 2>/dev/null || true; fi
  done
}
cleanup() {
  rc=$?
  stop_daemons
  if [ "$rc" = 0 ] && [ -z "${KEEP:-}" ]; then rm -rf "$D"; else echo "slurm_test: kept $D"; fi
}
trap cleanup EXIT
trap 'exit 1' INT TERM

HOST=$(hostname -s)
mkdir -p "$D/state" "$D/spool" "$D/munge" "$D/out" "$D/work"
chmod 700 "$D/munge"

# --- munge: its own key, socket, pid and seed files.
dd if=/dev/urandom of="$D/munge/munge.key" bs=1024 count=1 2>/dev/null
chmod 400 "$D/munge/munge.key"
munged --force --socket="$D/munge/munge.socket" --key-file="$D/munge/munge.key" \
  --pid-file="$D/munged.pid" --log-file="$D/munge/munged.log" --seed-file="$D/munge/munged.seed" \
  || fail "munged did not start"

# --- Slurm: one node, one partition, no cgroups, no accounting.
CPUS=$(nproc)
cat >"$D/slurm.conf" <<EOF
ClusterName=foresight-test
SlurmctldHost=$HOST(127.0.0.1)
SlurmctldPort=16817
SlurmdPort=16818
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$D/munge/munge.socket
StateSaveLocation=$D/state
SlurmdSpoolDir=$D/spool
SlurmctldPidFile=$D/slurmctld.pid
SlurmdPidFile=$D/slurmd.pid
SlurmctldLogFile=$D/slurmctld.log
SlurmdLogFile=$D/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
MinJobAge=600
KillWait=5
NodeName=$HOST NodeAddr=127.0.0.1 CPUs=$CPUS State=UNKNOWN
PartitionName=test Nodes=$HOST Default=YES MaxTime=INFINITE State=UP OverSubscribe=FORCE:4
EOF
export SLURM_CONF="$D/slurm.conf"
slurmctld -c -f "$SLURM_CONF" || fail "slurmctld did not start"
slurmd -f "$SLURM_CONF" || fail "slurmd did not start"

# Wait for the node to be idle (at most 60 s).
i=0
until sinfo -h -o '%T' 2>/dev/null | grep -qx 'idle'; do
  i=$((i + 1))
  [ "$i" -le 120 ] || fail "the node did not come up: $(sinfo -h -o '%T %E' 2>&1)"
  sleep 0.5
done
say "cluster up: $(sinfo -h -o '%P %D %T %c')"

# --- The docs' array script, with this test's program, experiment and N.
N=3
cat >"$D/work/run-shards.sbatch" <<EOF
#!/bin/sh
#SBATCH --job-name=foresight
#SBATCH --cpus-per-task=1
#SBATCH --time=00:20:00
#SBATCH --requeue
#SBATCH --output=$D/out/shard-%a-%j.out
N=$N
exec "$FORESIGHT" run "$EXP" \\
  --out "results/shard-\$SLURM_ARRAY_TASK_ID" --jobs "\$SLURM_CPUS_PER_TASK" \\
  --shard "\$SLURM_ARRAY_TASK_ID/\$N" --resume -q
EOF
cd "$D/work"
jid=$(sbatch --parsable --chdir="$D/work" --array=1-$N run-shards.sbatch) || fail "sbatch refused the array job"
mid=$(sbatch --parsable --chdir="$D/work" --dependency=afterok:"$jid" --output="$D/out/merge-%j.out" --wrap \
  "'$FORESIGHT' merge results/all/results.db results/shard-*/results.db && '$FORESIGHT' summary results/all") \
  || fail "sbatch refused the merge job"
say "array job $jid, merge job $mid"

rows() {  # rows in a results database (0 when absent or not yet readable)
  python3 - "$1" <<'PY'
import sqlite3, sys, os
p = sys.argv[1]
if not os.path.exists(p):
    print(0); sys.exit()
try:
    c = sqlite3.connect("file:" + p + "?mode=ro", uri=True, timeout=2)
    print(c.execute("SELECT count(*) FROM trials").fetchone()[0])
except Exception:
    print(0)
PY
}

# --- Requeue shard 2 in the middle of its run.
i=0
while :; do
  n=$(rows results/shard-2/results.db)
  [ "$n" -gt 0 ] && break
  st=$(squeue -h -j "${jid}_2" -o '%T' 2>/dev/null || true)
  [ -n "$st" ] || fail "shard 2 ended before it could be requeued (the experiment is too short for this test)"
  i=$((i + 1))
  [ "$i" -le 600 ] || fail "shard 2 wrote no row in 120 s"
  sleep 0.2
done
scontrol requeue "${jid}_2" || fail "scontrol requeue ${jid}_2 refused"
# Slurm makes a requeued job wait about two minutes before it is eligible
# again: once it is pending, let it start in 3 s. Not at once: slurmd
# refuses a launch whose credential dates from the second in which the
# killed instance's credential was revoked ("Job credential revoked", the
# task then fails and the merge job, which waits for it, never runs).
i=0
until [ "$(squeue -h -j "${jid}_2" -o '%T' 2>/dev/null)" = PENDING ]; do
  i=$((i + 1))
  [ "$i" -le 300 ] || fail "shard 2 did not go back to pending after the requeue"
  sleep 0.1
done
scontrol update JobId="${jid}_2" StartTime=now+3 || fail "could not release the requeued shard"
before=$n
say "requeued shard 2 after $before rows"

# --- Wait for the merge job (at most 15 minutes).
i=0
while squeue -h -j "$mid" 2>/dev/null | grep -q .; do
  i=$((i + 1))
  [ "$i" -le 900 ] || fail "the merge job did not finish in 15 minutes"
  # A shard that failed leaves the merge job waiting for ever: say so now.
  [ "$(squeue -h -j "$mid" -o '%r' 2>/dev/null)" != DependencyNeverSatisfied ] ||
    fail "the merge job can never start: a shard failed"
  sleep 1
done
[ -f results/all/results.db ] || fail "the merge job wrote no results/all/results.db: $(cat "$D"/out/merge-*.out 2>/dev/null)"
restarts=$(scontrol show job "${jid}_2" 2>/dev/null | sed -n 's/.*Restarts=\([0-9]*\).*/\1/p' | head -n 1)
say "shard 2 restarts: ${restarts:-unknown}"
[ "${restarts:-0}" -ge 1 ] || fail "shard 2 was not restarted (Restarts=${restarts:-?})"
after=$(rows results/shard-2/results.db)
[ "$after" -gt "$before" ] || fail "shard 2 had all its rows ($after) when it was requeued: not a mid-run requeue"
say "shard 2: $before rows when requeued, $after after its resumed run"

# --- One uninterrupted run of the same experiment, outside Slurm.
"$FORESIGHT" run "$EXP" --out "$D/work/whole" --jobs 2 -q >/dev/null || fail "the reference run failed"

# --- Compare every row, timing columns aside, and the summaries' deterministic keys.
python3 - "$D/work/results/all/results.db" "$D/work/whole/results.db" \
          "$D/work/results/all/summary.json" "$D/work/whole/summary.json" <<'PY' || fail "merged results differ from one run"
import json, sqlite3, sys
def timing(name):
    # planning_time_ms_*, plan_times_ms, *_time_ms: wall clock; row_hash covers them too
    return "time" in name or name == "row_hash"
def rows(path):
    c = sqlite3.connect("file:" + path + "?mode=ro", uri=True)
    cur = c.execute("SELECT * FROM trials")
    cols = [d[0] for d in cur.description]
    keep = [i for i, n in enumerate(cols) if not timing(n)]
    out = sorted(tuple(r[i] for i in keep) for r in cur.fetchall())
    return [cols[i] for i in keep], out
ca, a = rows(sys.argv[1])
cb, b = rows(sys.argv[2])
assert ca == cb, ("columns", ca, cb)
assert len(a) == len(set(a)), "a row is duplicated in the merged database"
assert a == b, "rows differ: %d merged vs %d whole, first difference %r" % (
    len(a), len(b), next((x for x in zip(a, b) if x[0] != x[1]), None))
def strip(j):
    if isinstance(j, dict):
        return {k: strip(v) for k, v in j.items() if not timing(k) and k not in ("completeness", "generated", "command")}
    if isinstance(j, list):
        return [strip(v) for v in j]
    return j
sa = strip(json.load(open(sys.argv[3])))
sb = strip(json.load(open(sys.argv[4])))
for k in set(sa) | set(sb):
    if k in ("experiment", "header", "host", "shard", "started"):
        continue
    assert sa.get(k) == sb.get(k), "summary.json differs at key %r" % k
print("rows equal: %d, summary equal" % len(a))
PY
say "PASS: 3 shards under Slurm, shard 2 requeued after $before rows and resumed, merged = one run"
