#!/usr/bin/env bash
# A real Slurm on this machine, to test the job templates of scripts/slurm/ (issue 17): starts a
# single-node cluster (munged, slurmctld and slurmd on localhost) from files in a temporary folder,
# submits the datagen array and, depending on it, the augment array over a small demo object set,
# waits for them, and checks that every merged <id>.h5 is byte-identical (cmp) to a single-process
# run with the same options. Nothing outside the temporary folder is written: the configuration is
# found through SLURM_CONF and the munge socket through AuthInfo, the daemons are stopped and the
# folder is removed on exit. Needs root and Debian's slurm-wlm and munge packages:
#   apt-get install slurm-wlm munge
#
# Usage: scripts/slurm/local-cluster.sh [--keep] [--timeout MIN] [--with-train] [--build DIR]
#   --keep         keep the temporary folder (configuration, daemon logs, job logs, outputs)
#   --timeout MIN  give up after MIN minutes in all (default 20): jobs are cancelled, exit 1
#   --with-train   also train a tiny model as a 2-task job of train.sbatch (gf-train --distributed)
#   --build DIR    the build folder holding bin/ (default: build beside scripts/)
# Exits 0 when every job completed and every file matched; otherwise 1 with the reason, and the log
# of each failed job.
set -euo pipefail

REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
BUILD=$REPO/build
KEEP=0
TIMEOUT_MIN=20
WITH_TRAIN=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --keep) KEEP=1; shift ;;
    --timeout) TIMEOUT_MIN=$2; shift 2 ;;
    --with-train) WITH_TRAIN=1; shift ;;
    --build) BUILD=$2; shift 2 ;;
    -h|--help) sed -n '2,17p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "local-cluster.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[[ $TIMEOUT_MIN =~ ^[0-9]+$ && $TIMEOUT_MIN -gt 0 ]] || {
  echo "local-cluster.sh: --timeout wants whole minutes, got '$TIMEOUT_MIN'" >&2; exit 2; }
[[ -d $BUILD ]] || { echo "local-cluster.sh: no build folder $BUILD (make build first)" >&2; exit 2; }
BUILD=$(cd "$BUILD" && pwd)
BIN=$BUILD/bin

START=$(date +%s)
DEADLINE=$((START + TIMEOUT_MIN * 60))
say() { printf '[local-cluster %4ds] %s\n' $(($(date +%s) - START)) "$*"; }
die() { printf '[local-cluster %4ds] FAILED: %s\n' $(($(date +%s) - START)) "$*" >&2; exit 1; }
left() { echo $((DEADLINE - $(date +%s))); }

# ---- preconditions ----
[[ $(id -u) -eq 0 ]] || die "needs root: slurmd launches the jobs and munged must own its key (SlurmUser=root)"
for tool in munged munge unmunge slurmctld slurmd sbatch squeue scontrol scancel sinfo srun; do
  command -v "$tool" >/dev/null ||
    die "'$tool' not found: apt-get install slurm-wlm munge (the binaries are in /usr/sbin and /usr/bin)"
done
for tool in gf-datasets gf-datagen gf-augment; do
  [[ -x $BIN/$tool ]] || die "$BIN/$tool not found (make build first)"
done
if [[ $WITH_TRAIN -eq 1 ]] && ! "$BIN/gf-train" --help 2>&1 | grep -q -- '--distributed'; then
  die "--with-train: $BIN/gf-train --help does not list --distributed (train.sbatch needs it)"
fi
# An outer Slurm job's variables would reach our sbatch (wrong cluster) and the single-process run
# (SLURM_ARRAY_TASK_ID shards it), so none of them is inherited.
while read -r var; do unset "$var"; done < <(compgen -e | grep '^SLURM_' || true)

# ---- the temporary folder and the clean-up ----
T=$(mktemp -d /tmp/gf-slurm.XXXXXX)
# munged refuses a socket below a folder that not everyone may traverse (mktemp makes it 0700).
chmod 711 "$T"
mkdir -p "$T/munge" "$T/state" "$T/spool" "$T/log" "$T/checkout" "$T/work"
chmod 755 "$T/munge"
export SLURM_CONF=$T/slurm.conf
JOBS=()          # every job submitted, cancelled on the way out
MUNGED_PID="" CTLD_PID="" SLURMD_PID=""

stop_pid() {  # stop_pid PID NAME: TERM, up to 15 s, then KILL; only the daemons started here
  local pid=$1
  [[ -n $pid ]] && kill -0 "$pid" 2>/dev/null || return 0
  kill -TERM "$pid" 2>/dev/null || true
  for _ in $(seq 30); do kill -0 "$pid" 2>/dev/null || return 0; sleep 0.5; done
  echo "local-cluster: $2 (pid $pid) did not stop, killing it" >&2
  kill -KILL "$pid" 2>/dev/null || true
}

cleanup() {
  local rc=$?
  set +e
  trap - INT TERM
  # Jobs first: slurmstepd and its tasks outlive slurmd, so a job still running when the daemons
  # stop would be left behind.
  if [[ ${#JOBS[@]} -gt 0 && -n $CTLD_PID ]] && kill -0 "$CTLD_PID" 2>/dev/null; then
    scancel "${JOBS[@]}" 2>/dev/null
    for _ in $(seq 60); do
      [[ -z $(squeue -h -o %i -t PENDING,RUNNING,COMPLETING,CONFIGURING,SUSPENDED 2>/dev/null) ]] && break
      sleep 0.5
    done
  fi
  # A daemon that started but failed its check has its pid only in its pid file (in our folder).
  stop_pid "${SLURMD_PID:-$(cat "$T/slurmd.pid" 2>/dev/null)}" slurmd
  stop_pid "${CTLD_PID:-$(cat "$T/slurmctld.pid" 2>/dev/null)}" slurmctld
  stop_pid "${MUNGED_PID:-$(cat "$T/munge/munged.pid" 2>/dev/null)}" munged
  if [[ $KEEP -eq 1 ]]; then
    echo "local-cluster: kept $T (SLURM_CONF=$T/slurm.conf; daemons stopped)"
  else
    rm -rf "$T"
  fi
  exit "$rc"
}
trap cleanup EXIT
trap 'echo "local-cluster: interrupted" >&2; exit 130' INT TERM

show_log() {  # show_log FILE [LINES]: the end of a log, indented, for a failure message
  if [[ -s $1 ]]; then
    echo "---- last ${2:-40} lines of $1" >&2
    tail -n "${2:-40}" "$1" | sed 's/^/    /' >&2
  else
    echo "---- $1: missing or empty" >&2
  fi
}

wait_for() {  # wait_for SECONDS WHAT COMMAND...: poll COMMAND every 0.5 s until it succeeds
  local limit=$(($(date +%s) + $1)) what=$2
  shift 2
  until "$@" >/dev/null 2>&1; do
    [[ $(date +%s) -lt $limit && $(left) -gt 0 ]] || return 1
    sleep 0.5
  done
  say "$what"
}

# ---- munge: its own key, socket, pid, log and seed file ----
# 1 KiB of random bytes is a valid key (what mungekey writes); mode 0400 and owned by the daemon's user.
head -c 1024 /dev/urandom > "$T/munge/munge.key"
chmod 400 "$T/munge/munge.key"
SOCKET=$T/munge/munge.socket
munged --socket="$SOCKET" --key-file="$T/munge/munge.key" --pid-file="$T/munge/munged.pid" \
  --log-file="$T/munge/munged.log" --seed-file="$T/munge/munged.seed" ||
  { show_log "$T/munge/munged.log"; die "munged did not start"; }
MUNGED_PID=$(cat "$T/munge/munged.pid")
munge -S "$SOCKET" -n | unmunge -S "$SOCKET" >/dev/null ||
  { show_log "$T/munge/munged.log"; die "munge credentials do not round-trip through $SOCKET"; }
say "munged up (pid $MUNGED_PID, socket $SOCKET)"

# ---- slurm.conf ----
# slurmd only serves the node whose name is this machine's short host name, and refuses a node
# configured with more CPUs or memory than it finds; slurmd -C prints exactly what it finds.
NODE=$(hostname -s)
NODE_LINE=$(slurmd -C | grep '^NodeName=') || die "slurmd -C printed no NodeName line"
[[ $NODE_LINE == "NodeName=$NODE "* ]] ||
  die "slurmd -C names the node '${NODE_LINE%% *}', hostname -s says '$NODE'"
CPUS=$(sed -n 's/.* CPUs=\([0-9]*\).*/\1/p' <<<"$NODE_LINE")
MEM=$(sed -n 's/.* RealMemory=\([0-9]*\).*/\1/p' <<<"$NODE_LINE")
[[ -n $CPUS && -n $MEM ]] || die "no CPUs/RealMemory in: $NODE_LINE"

port_free() { ! (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }
# Two free ports, not Slurm's 6817/6818, so a real Slurm on this machine is not disturbed.
CTLD_PORT="" SLURMD_PORT=""
for p in $(seq $((17000 + RANDOM % 2000 * 2)) 2 21000); do
  if port_free "$p" && port_free $((p + 1)); then CTLD_PORT=$p SLURMD_PORT=$((p + 1)); break; fi
done
[[ -n $CTLD_PORT ]] || die "no two free TCP ports in 17000-21001"

: > "$T/plugstack.conf"  # no SPANK plugins: /etc/slurm/plugstack.conf is the system's business
cat > "$SLURM_CONF" <<EOF
# Generated by scripts/slurm/local-cluster.sh: a one-node test cluster, every file below $T.
ClusterName=gflocal
SlurmctldHost=$NODE(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$SOCKET
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/log/slurmctld.log
SlurmdLogFile=$T/log/slurmd.log
PlugStackConfig=$T/plugstack.conf
# No cgroups (a container may not delegate them): processes are tracked through /proc, tasks not
# bound; so no cgroup.conf is needed.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
MpiDefault=none
SwitchType=switch/none
# No accounting database: job states come from squeue and scontrol, final records from jobcomp.
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/filetxt
JobCompLoc=$T/log/jobcomp.txt
# Finished jobs stay visible to squeue/scontrol for an hour (the whole test), and a job whose
# dependency failed is cancelled instead of pending for ever.
MinJobAge=3600
DependencyParameters=kill_invalid_depend
ReturnToService=2
MailProg=/bin/true
# Jobs inherit slurmd's nice value (19 below), so the test yields to other work on the machine.
PropagatePrioProcess=0
SlurmctldTimeout=30
SlurmdTimeout=60
$NODE_LINE NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=local Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
EOF

# ---- the daemons (they fork into the background and write their pid files) ----
nice -n 19 slurmctld || { show_log "$T/log/slurmctld.log"; die "slurmctld did not start"; }
wait_for 30 "slurmctld up (port $CTLD_PORT)" test -s "$T/slurmctld.pid" ||
  { show_log "$T/log/slurmctld.log"; die "slurmctld wrote no pid file"; }
CTLD_PID=$(cat "$T/slurmctld.pid")
wait_for 30 "slurmctld answers" bash -c 'scontrol ping | grep -q UP' ||
  { show_log "$T/log/slurmctld.log"; die "slurmctld does not answer scontrol ping"; }
nice -n 19 slurmd || { show_log "$T/log/slurmd.log"; die "slurmd did not start"; }
wait_for 30 "slurmd up (port $SLURMD_PORT)" test -s "$T/slurmd.pid" ||
  { show_log "$T/log/slurmd.log"; die "slurmd wrote no pid file"; }
SLURMD_PID=$(cat "$T/slurmd.pid")
node_idle() { [[ $(sinfo -h -N -n "$NODE" -o %T) == idle ]]; }
wait_for 60 "node $NODE idle: $CPUS CPUs, $MEM MB" node_idle || {
  sinfo -N -l -R >&2 || true; show_log "$T/log/slurmctld.log"; show_log "$T/log/slurmd.log"
  die "node $NODE did not become idle"; }

# ---- the demo objects and the options both runs share ----
# 2 per category with half held out: 20 objects, 10 train and 10 test, so augment's --split train
# skips objects inside the shards. Small candidate counts and chunks (several checkpoint chunks per
# object are merged) keep the whole test within minutes on 2 cores.
W=$T/work
nice -n 19 "$BIN/gf-datasets" generate --output "$W/objects" --per_category 2 --test_fraction 0.5 \
  --seed 0 --threads 1 > "$T/log/objects.log" 2>&1 || { show_log "$T/log/objects.log"; die "gf-datasets generate"; }
N_OBJECTS=$(find "$W/objects/meshes" -name '*.ply' | wc -l)
say "demo objects: $N_OBJECTS in $W/objects"
DATAGEN_OPTS=(--seed 0 --antipodal 300 --random 60 --far 10 --chunk_size 100)
AUGMENT_OPTS=(--seed 0 --split train --max_parents 10 --chunk_size 50)
# Array sizes that do not divide the 20 objects, so the shards are uneven.
DATAGEN_TASKS=3
AUGMENT_TASKS=3

# ---- the arrays ----
# Submitted from a folder that stands for a fresh checkout: build/ (a link to the real one) and no
# logs/ folder; so the templates run with their own defaults for the binaries and the logs.
ln -s "$BUILD" "$T/checkout/build"
# The templates' cluster defaults (8 CPUs, 4 GB, 4 h) would never start on a 2-core node; the
# command line overrides them, as a user on a small node would.
SMALL=(--cpus-per-task=1 --mem=1G --time="$TIMEOUT_MIN")

wait_job() {  # wait_job ID NAME TASKS: progress until all TASKS are finished; fail on any but COMPLETED
  local id=$1 name=$2 tasks=$3 last="" last_print=0 lines summary done_count
  while :; do
    lines=$(squeue -h -r -t all -j "$id" -o '%i %T %r' 2>/dev/null || true)
    # "2 RUNNING, 1 PENDING(Resources)": sorted, so the line changes only when the states do.
    summary=$(awk 'NF {s=$2; if ($2=="PENDING") s=s"("$3")"; n[s]++} END {for (s in n) print n[s], s}' \
      <<<"$lines" | sort -k2 | paste -sd, - | sed 's/,/, /g')
    if [[ $summary != "$last" || $(($(date +%s) - last_print)) -ge 30 ]]; then
      say "$name (job $id): ${summary:-no tasks listed}"
      last=$summary last_print=$(date +%s)
    fi
    # A reason that no waiting cures: the request does not fit the node, or a dependency failed.
    if grep -Eq 'PENDING .*(PartitionConfig|BadConstraints|PartitionNodeLimit|PartitionTimeLimit|DependencyNeverSatisfied|ReqNodeNotAvail|Held|launch_failed)' <<<"$lines"; then
      die "$name (job $id) can never start: $(grep PENDING <<<"$lines" | head -1)"
    fi
    done_count=$(grep -Ec ' (COMPLETED|FAILED|CANCELLED|TIMEOUT|NODE_FAIL|OUT_OF_MEMORY|PREEMPTED|BOOT_FAIL|DEADLINE) ' <<<"$lines" || true)
    [[ $done_count -ge $tasks ]] && break
    [[ $(left) -gt 0 ]] || { squeue -r -t all >&2 || true; die "timeout after $TIMEOUT_MIN min waiting for $name (job $id)"; }
    sleep 2
  done
  local bad
  bad=$(awk '$2 != "COMPLETED" {print $1}' <<<"$lines" | sort -t_ -k2n)
  if [[ -n $bad ]]; then
    local task info
    for task in $bad; do
      info=$(scontrol show job -o "$task")
      echo "---- $name task $task: $(grep -o 'JobState=[^ ]* Reason=[^ ]*' <<<"$info")" \
        "$(grep -o 'ExitCode=[^ ]*' <<<"$info" | head -1)" >&2
      show_log "$(sed -n 's/.* StdOut=\([^ ]*\).*/\1/p' <<<"$info")"
      # A task that failed before its script ran (e.g. its log could not be opened) has only this.
      grep -F "[$(sed -n 's/^JobId=\([0-9]*\).*/\1/p' <<<"$info")." "$T/log/slurmd.log" | grep -i error |
        tail -5 | sed 's/^/    slurmd: /' >&2 || true
    done
    die "$name (job $id): $(wc -w <<<"$bad") of $tasks tasks did not complete"
  fi
  say "$name (job $id): all $tasks tasks COMPLETED"
}

check_shards() {  # check_shards JOB STAGE TASKS EXPECTED: each task did its own shard; they add up
  local job=$1 stage=$2 tasks=$3 expected=$4 k log total=0 n
  for k in $(seq 0 $((tasks - 1))); do
    log=$T/checkout/gf-$stage-${job}_$k.out
    [[ -s $log ]] || die "no log $log: the template's --output did not work"
    # Without the array variables every task would do the whole set, which also ends in identical
    # files; so the log must show the task's own shard.
    n=$(sed -n "s/.*$stage: shard $k\/$tasks: \([0-9]*\) objects.*/\1/p" "$log")
    [[ -n $n ]] || { show_log "$log"; die "$stage task $k did not work on shard $k/$tasks"; }
    total=$((total + n))
  done
  [[ $total -eq $expected ]] || die "$stage: the shards selected $total objects in all, expected $expected"
  say "$stage: $tasks shards, $total objects in all, logs in the submit folder"
}

cd "$T/checkout"
DG=$(sbatch --parsable "${SMALL[@]}" --array=0-$((DATAGEN_TASKS - 1)) "$REPO/scripts/slurm/datagen.sbatch" \
  "$W/objects" "$W/slurm/grasps" "${DATAGEN_OPTS[@]}") || die "sbatch datagen.sbatch was refused"
JOBS+=("$DG")
AU=$(sbatch --parsable "${SMALL[@]}" --array=0-$((AUGMENT_TASKS - 1)) --dependency=afterok:"$DG" \
  "$REPO/scripts/slurm/augment.sbatch" "$W/objects" "$W/slurm/grasps" "$W/slurm/mined" \
  "${AUGMENT_OPTS[@]}") || die "sbatch augment.sbatch was refused"
JOBS+=("$AU")
say "submitted datagen array $DG (${DATAGEN_TASKS} tasks) and augment array $AU (${AUGMENT_TASKS} tasks, after datagen)"
wait_job "$DG" datagen "$DATAGEN_TASKS"
wait_job "$AU" augment "$AUGMENT_TASKS"
cd "$REPO"
N_TRAIN=$(grep -o '"split": *"train"' "$W/objects/manifest.json" | wc -l)
check_shards "$DG" datagen "$DATAGEN_TASKS" "$N_OBJECTS"
check_shards "$AU" augment "$AUGMENT_TASKS" "$N_TRAIN"

# ---- the single-process reference: same options, no --shard, all cores ----
run_single() {  # run_single NAME COMMAND...: niced, bounded by the time left
  local name=$1 rc=0
  shift
  say "single-process $name"
  # (timeout 0 would mean no limit at all)
  [[ $(left) -gt 0 ]] || die "timeout after $TIMEOUT_MIN min, before the single-process $name"
  timeout "$(left)" nice -n 19 "$@" --progress=false > "$T/log/single-$name.log" 2>&1 || rc=$?
  [[ $rc -ne 124 ]] || die "timeout after $TIMEOUT_MIN min in the single-process $name"
  [[ $rc -eq 0 ]] || { show_log "$T/log/single-$name.log"; die "single-process $name failed (exit $rc)"; }
}
run_single datagen "$BIN/gf-datagen" --objects "$W/objects" --output "$W/single/grasps" \
  --threads 2 "${DATAGEN_OPTS[@]}"
run_single augment "$BIN/gf-augment" --objects "$W/objects" --grasps "$W/single/grasps" \
  --output "$W/single/mined" --threads 2 "${AUGMENT_OPTS[@]}"

# ---- byte-for-byte ----
# The grasp files record the options without folders, shard and threads, and HDF5 object times are
# off, so nothing in them depends on how the run was split: they must be identical. (The
# <stage>_options.json beside them record the run itself — folders, threads — and are not compared.)
compare() {  # compare STAGE EXPECTED
  local stage=$1 expected=$2 a=$W/single/$1 b=$W/slurm/$1 f n=0 differ=0
  diff <(cd "$a" && ls -- *.h5) <(cd "$b" && ls -- *.h5) >&2 ||
    die "$stage: the single-process run (<) and the Slurm arrays (>) wrote different files"
  for f in "$a"/*.h5; do
    n=$((n + 1))
    cmp "$f" "$b/${f##*/}" >&2 || differ=$((differ + 1))
  done
  [[ $differ -eq 0 ]] || die "$stage: $differ of $n files differ between $a and $b"
  [[ $n -eq $expected ]] || die "$stage: $n files, expected $expected"
  say "$stage: all $n <id>.h5 byte-identical to the single-process run"
}
compare grasps "$N_OBJECTS"
compare mined "$N_TRAIN"

# ---- optional: a 2-process training job through train.sbatch ----
if [[ $WITH_TRAIN -eq 1 ]]; then
  nice -n 19 "$BIN/gf-datasets" render --objects "$W/objects" --output "$W/observations" --seed 0 \
    --clouds 2 --threads 2 --progress=false > "$T/log/render.log" 2>&1 ||
    { show_log "$T/log/render.log"; die "gf-datasets render"; }
  cd "$T/checkout"
  TR=$(sbatch --parsable --nodes=1 --ntasks-per-node=2 --cpus-per-task=1 --mem=2G --time="$TIMEOUT_MIN" \
    "$REPO/scripts/slurm/train.sbatch" --config "$REPO/configs/train/robust.json" \
    --objects "$W/objects" --grasps "$W/slurm/grasps" --observations "$W/observations" \
    --mined "$W/slurm/mined" --output "$W/slurm/model" --seed 0 --epochs 1 --epoch_samples 64 \
    --threads 1) || die "sbatch train.sbatch was refused"
  JOBS+=("$TR")
  say "submitted train job $TR (2 tasks)"
  wait_job "$TR" train 1
  cd "$REPO"
  TRAIN_LOG=$T/checkout/gf-train-$TR.out
  [[ -s $W/slurm/model/model.pt ]] || { show_log "$TRAIN_LOG"; die "train: no model.pt"; }
  # srun --label prefixes each rank's lines with "<rank>: ": both must have run.
  for rank in 0 1; do
    grep -q "^ *$rank: " "$TRAIN_LOG" || { show_log "$TRAIN_LOG"; die "train: no output of rank $rank"; }
  done
  say "train: 2 processes trained $W/slurm/model/model.pt ($(grep -m1 -o 'rendezvous .*' "$TRAIN_LOG"))"
  # The same training in one process: with the default ordered reduction the two runs' weights are
  # bit for bit the same, so every loss and held-out figure of metrics.csv must be too (the time and
  # rate columns are not compared).
  nice -n 19 "$BIN/gf-train" --config "$REPO/configs/train/robust.json" \
    --objects "$W/objects" --grasps "$W/single/grasps" --observations "$W/observations" \
    --mined "$W/single/mined" --output "$W/single/model" --seed 0 --epochs 1 --epoch_samples 64 \
    --threads 1 --progress=false > "$T/log/train-single.log" 2>&1 ||
    { show_log "$T/log/train-single.log"; die "single-process gf-train"; }
  figures() {  # metrics.csv without its train_seconds and samples_per_s columns
    awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) skip[i] = ($i == "train_seconds" || $i == "samples_per_s") }
      { line = ""; for (i = 1; i <= NF; ++i) if (!skip[i]) line = line $i ","; print line }' "$1"
  }
  if ! diff <(figures "$W/single/model/metrics.csv") <(figures "$W/slurm/model/metrics.csv") > "$T/log/train-diff.txt"; then
    show_log "$T/log/train-diff.txt"
    die "train: the 2-process run's metrics.csv differs from the single process's"
  fi
  say "train: metrics.csv (losses, held-out figures) identical to a single-process run"
fi

say "passed: $DATAGEN_TASKS-task datagen and $AUGMENT_TASKS-task augment arrays byte-identical to one process, in $(($(date +%s) - START)) s"
