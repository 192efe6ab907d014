#!/usr/bin/env bash
# Faults injected into the stages (issue 19; docs/reliability.md): for gf-datagen, gf-augment,
# gf-datasets render, gf-train and gf-evaluate, on a small fixture of their own making,
#   kill     KILLS trials: kill -9 at a random moment, then the same command again to the end: the
#            final files must be byte-identical to an uninterrupted run's, less what records the
#            run rather than its result (timings, the thread count and resume flag; see normalised;
#            gf-train's checkpoints are not compared, its model.pt and metrics are);
#   full     the output on a tmpfs too small for it: a non-zero exit naming the lack of space, every
#            file under a final name the uninterrupted run's (or, for one rewritten as the stage
#            goes, whole), and the same command, once the tmpfs is grown, completes identical to it;
#   readonly an output folder the user may not write (as root, the stage runs as user nobody);
#   deleted  an input file deleted while the stage runs (one thread, 30 % into its time): success
#            with the uninterrupted run's files, a warning naming it and the rest done, or an error
#            naming it — never a crash or a hang.
# The full-disk test needs root (a tmpfs mount) and is skipped without it.
# Usage: scripts/faults.sh [--stages datagen,augment,...] [--kills N]
#   [--seed S] [--work DIR] [--bin DIR]. Prints a table and writes it to <work>/faults.md.
set -euo pipefail

BIN=build/bin
WORK=/tmp/gf-faults
KILLS=10
SEED=19
STAGES=datagen,augment,render,train,evaluate
while [[ $# -gt 0 ]]; do
  case "$1" in
    --bin) BIN=$2; shift 2 ;;
    --work) WORK=$2; shift 2 ;;
    --kills) KILLS=$2; shift 2 ;;
    --seed) SEED=$2; shift 2 ;;
    --stages) STAGES=$2; shift 2 ;;
    -h|--help) sed -n '2,17p' "$0"; exit 0 ;;
    *) echo "faults.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
for tool in gf-datasets gf-datagen gf-augment gf-train gf-evaluate; do
  [[ -x $BIN/$tool ]] || { echo "faults.sh: $BIN/$tool not found (make build first)" >&2; exit 2; }
done
BIN=$(cd "$BIN" && pwd)
CONFIGS=$(cd "$(dirname "$0")/.." && pwd)/configs
RANDOM=$SEED
FIX=$WORK/fixture
rm -rf "$WORK"
mkdir -p "$WORK"
chmod 755 "$WORK"
LOG=$WORK/log
mkdir -p "$LOG"

# A full disk needs a tmpfs mount (root with CAP_SYS_ADMIN); without one that test is skipped, and
# said so. An unwritable folder: as root, the stage runs as user nobody (root writes anywhere).
mkdir -p "$WORK/probe"
CAN_MOUNT=0
if mount -t tmpfs -o size=64k tmpfs "$WORK/probe" 2>/dev/null; then
  CAN_MOUNT=1
  umount "$WORK/probe"
fi
rmdir "$WORK/probe"
cleanup() { for m in "$WORK"/*/run; do mountpoint -q "$m" 2>/dev/null && umount "$m"; done; true; }
trap cleanup EXIT

# ---- the stages, small: each function runs the stage with its output in $1 (extra flags after) ----
# One thread where a stage's order matters to the deleted-input test; all stages are deterministic
# for any thread count.
run_datagen() {
  local out=$1; shift
  "$BIN/gf-datagen" --objects "$FIX/objects" --output "$out" --seed 0 --antipodal 300 --random 60 \
    --far 10 --chunk_size 64 --progress false "$@"
}
run_render() {
  local out=$1; shift
  "$BIN/gf-datasets" render --objects "$FIX/objects" --output "$out" --seed 0 --clouds 6 \
    --progress false "$@"
}
run_augment() {
  local out=$1; shift
  "$BIN/gf-augment" --objects "$FIX/objects" --grasps "$FIX/grasps" --output "$out" --seed 0 \
    --max_parents 20 --progress false "$@"
}
run_train() {
  local out=$1; shift
  local resume=()
  [[ -d $out/checkpoints ]] && resume=(--resume)
  "$BIN/gf-train" --config "$CONFIGS/train/robust.json" --objects "$FIX/objects" \
    --grasps "$FIX/grasps" --observations "$FIX/observations" --output "$out" --seed 0 \
    --epochs 4 --threads 1 --progress false "${resume[@]}" "$@"
}
run_evaluate() {
  local out=$1; shift
  "$BIN/gf-evaluate" --objects "$FIX/objects" --observations "$FIX/observations" \
    --model "$FIX/model" --output "$out" --seed 0 --split "" --protocol sim,robot \
    --samplers gpd+uniform --methods S,S+E --grasps 4 --steps 5 --placements 1 --robot_samples 12 \
    --robot_top 3 --robot_steps 5 --render_grasps 0 --progress false "$@"
}
# The input a run of the stage reads last (deleted-input test) and what the error must name.
input_to_delete() {
  case $1 in
    datagen|render) echo "$FIX/objects/meshes/$(last_object).ply" ;;
    augment) echo "$FIX/grasps/$(last_object).h5" ;;
    train|evaluate) echo "$FIX/observations/$(last_object).h5" ;;
  esac
}
last_object() { ls "$FIX/objects/meshes" | grep '\.ply$' | sort | tail -1 | sed 's/\.ply$//'; }

# Files that must be identical: every regular file except logs and hidden temporaries. What records
# the run rather than its result is taken out first: the thread count and the resume flag in
# <stage>_options.json (the deleted-input run uses one thread; a restarted gf-train is --resume),
# the timings in metrics.csv (train_seconds, samples_per_s), train_summary.json (and the epoch it
# resumed from) and report.md.
# gf-train's checkpoints are left out: they hold the run's timings and libtorch's optimizer state
# keyed by memory addresses; the weights are compared in model.pt, the losses in metrics.csv.
comparable_files() {
  [[ -d $1 ]] || return 0  # killed before it made its folder
  (cd "$1" && find . -type f ! -name '.*' ! -path '*/.*' ! -name '*.log' ! -path './checkpoints/*' |
    sort)
}
normalised() {  # normalised DIR FILE
  local dir=$1 f=$1/$2
  case $(basename "$f") in
    metrics.csv)
      awk -F, 'NR==1{for(i=1;i<=NF;i++) if($i=="train_seconds"||$i=="samples_per_s") drop[i]=1}
               {s=""; for(i=1;i<=NF;i++) if(!drop[i]) s=s $i ","; print s}' "$f" ;;
    *_options.json) sed -e '/"threads"/d' -e '/"resume"/d' "$f" ;;
    train_summary.json) sed -e '/"seconds"/d' -e '/"samples_per_second"/d' -e '/"resumed_from_epoch"/d' "$f" ;;
    report.md) grep -v '^Wall time:' "$f" ;;
    *) cat "$f" ;;
  esac
}
# same_files REF OUT: 0 when OUT has REF's files, each identical; prints the first difference.
same_files() {
  local ref=$1 out=$2
  if ! diff <(comparable_files "$ref") <(comparable_files "$out") > "$WORK/diff.txt"; then
    echo "file lists differ: $(head -3 "$WORK/diff.txt" | tr '\n' ' ')"; return 1
  fi
  local f
  while read -r f; do
    cmp -s <(normalised "$ref" "$f") <(normalised "$out" "$f") || { echo "differs: $f"; return 1; }
  done < <(comparable_files "$ref")
}
# whole FILE: a complete file of its kind — for those a stage rewrites as it goes (gf-train's
# curve.png, model.pt and metrics.csv after each epoch), which may rightly differ from the end's.
whole() {
  case $1 in
    *.png) [[ $(tail -c 8 "$1" | od -An -tx1 | tr -d ' \n') == 49454e44ae426082 ]] ;;  # IEND
    *.pt) tail -c 22 "$1" | od -An -tx1 | tr -d ' \n' | grep -q '^504b0506' ;;  # zip's end record
    *.csv) [[ $(tail -c 1 "$1" | od -An -tx1 | tr -d ' ') == 0a ]] ;;
    *) false ;;
  esac
}
# partial_ok REF OUT: every file OUT holds under a final name is the full run's or, for one a stage
# rewrites as it goes, whole.
partial_ok() {
  local ref=$1 out=$2 f
  while read -r f; do
    [[ -f $ref/$f ]] || { echo "not in the full run: $f"; return 1; }
    cmp -s <(normalised "$ref" "$f") <(normalised "$out" "$f") || whole "$out/$f" ||
      { echo "half-written: $f"; return 1; }
  done < <(comparable_files "$out")
}
stale_temporaries() { find "$1" -name '.*.tmp.*' 2>/dev/null | wc -l; }
crashed() { [[ $1 -ge 128 ]]; }  # killed by a signal: a crash

declare -A RESULT
note() { RESULT[$1,$2]=$3; echo "  $1 $2: $3"; }

# KILLS trials, each on a fresh output folder: the stage killed at a random moment of its
# uninterrupted duration (5 %..95 %, from the script's seed), then run again to the end.
fault_kill() {
  local stage=$1 ref=$WORK/$1/ref ms_total=$2
  local i ms landed=0 interrupted=0 failures=""
  for ((i = 0; i < KILLS; ++i)); do
    local out=$WORK/$stage/run
    rm -rf "$out"
    ms=$(((RANDOM * 32768 + RANDOM) % (ms_total * 9 / 10 + 1) + ms_total / 20))
    # The stage runs in a process group of its own (job control on), so that kill -9 reaches the
    # stage binary and its reader children, not only the subshell that runs the function.
    set -m
    "run_$stage" "$out" > "$LOG/$stage.kill$i.out" 2>&1 &
    local pid=$!
    set +m
    sleep "$(printf '%d.%03d' $((ms / 1000)) $((ms % 1000)))"
    if kill -9 -- "-$pid" 2>/dev/null; then landed=$((landed + 1)); fi
    wait "$pid" 2>/dev/null || true
    while pgrep -g "$pid" > /dev/null; do sleep 0.05; done  # every process of the group gone
    same_files "$ref" "$out" > /dev/null || interrupted=$((interrupted + 1))  # work was left
    local rc=0 why
    "run_$stage" "$out" > "$LOG/$stage.kill$i.restart.out" 2>&1 || rc=$?
    if [[ $rc != 0 ]]; then
      failures+=" trial $i (killed at $ms ms): the restart exited $rc;"
    elif ! why=$(same_files "$ref" "$out"); then
      failures+=" trial $i (killed at $ms ms): $why;"
    fi
    stale=$(( ${stale:-0} + $(stale_temporaries "$out") ))
  done
  if [[ -n $failures ]]; then
    note "$stage" kill "FAIL:$failures"
  else
    note "$stage" kill "ok: $landed of $KILLS kills landed mid-run, $interrupted left work undone; every restart identical ($(comparable_files "$ref" | wc -l) files; ${stale} stale temporaries left)"
  fi
  stale=0
}

fault_full() {
  local stage=$1 ref=$WORK/$1/ref mnt=$WORK/$1/run
  if [[ $CAN_MOUNT == 0 ]]; then
    note "$stage" full "skipped: no tmpfs mount on this machine (needs root with CAP_SYS_ADMIN)"
    return
  fi
  local bytes
  bytes=$(du -sb "$ref" | cut -f1)
  local size=$((bytes / 2 / 4096 * 4096))
  [[ $size -ge 8192 ]] || size=8192
  rm -rf "$mnt"
  mkdir -p "$mnt"
  mount -t tmpfs -o size=$size tmpfs "$mnt"
  local rc=0
  "run_$stage" "$mnt" > "$LOG/$stage.full.out" 2>&1 || rc=$?
  local first_rc=$rc
  local msg
  msg=$(grep -m1 -i 'no space\|space left\|disk full\|quota' "$LOG/$stage.full.out" || true)
  local verdict
  if crashed $rc; then
    verdict="FAIL: crashed (exit $rc) on a full disk"
  elif [[ $rc == 0 ]]; then
    verdict="FAIL: exit 0 with $size bytes for $bytes"
  elif [[ -z $msg ]]; then
    verdict="FAIL: exit $rc without naming the lack of space ($(tail -1 "$LOG/$stage.full.out"))"
  elif ! why=$(partial_ok "$ref" "$mnt"); then
    verdict="FAIL: $why"
  else
    mount -o remount,size=$((bytes * 4 + 1048576)) "$mnt"
    rc=0
    "run_$stage" "$mnt" > "$LOG/$stage.full_rerun.out" 2>&1 || rc=$?
    if [[ $rc != 0 ]]; then
      verdict="FAIL: the rerun with space exited $rc"
    elif ! why=$(same_files "$ref" "$mnt"); then
      verdict="FAIL: the rerun with space: $why"
    else
      verdict="ok: exit $first_rc, '$(echo "$msg" | sed 's/^\[[^]]*\] \[[a-z]*\] *//' | cut -c1-110)'; rerun identical"
    fi
  fi
  umount "$mnt"
  note "$stage" full "$verdict"
}

fault_readonly() {
  local stage=$1 dir=$WORK/$1/readonly
  if [[ $CAN_DROP == 0 ]]; then
    note "$stage" readonly "skipped: user nobody cannot read the binaries or configs here"
    return
  fi
  mkdir -p "$dir"
  chmod 555 "$dir"
  local rc=0
  # As user nobody (root writes anywhere): the folder exists and may not be written.
  if [[ $(id -u) == 0 ]]; then
    ( export -f "run_$stage"; export BIN FIX CONFIGS
      setpriv --reuid=nobody --regid=nogroup --clear-groups env HOME=/tmp bash -c "run_$stage '$dir/out'" ) \
      > "$LOG/$stage.readonly.out" 2>&1 || rc=$?
  else
    "run_$stage" "$dir/out" > "$LOG/$stage.readonly.out" 2>&1 || rc=$?
  fi
  local msg
  # The error must name the folder (a binary nobody may not run would say "permission denied" too).
  msg=$(grep -m1 "$dir/out.*\(Permission denied\|Read-only\)" "$LOG/$stage.readonly.out" || true)
  if crashed $rc; then
    note "$stage" readonly "FAIL: crashed (exit $rc)"
  elif [[ $rc == 0 || -z $msg ]]; then
    note "$stage" readonly "FAIL: exit $rc ($(tail -1 "$LOG/$stage.readonly.out"))"
  else
    note "$stage" readonly "ok: exit $rc, '$(echo "$msg" | sed 's/^\[[^]]*\] \[[a-z]*\] *//' | cut -c1-110)'"
  fi
}

fault_deleted() {
  local stage=$1 ref=$WORK/$1/ref seconds=$2 out=$WORK/$1/run
  rm -rf "$out"
  local input
  input=$(input_to_delete "$stage")
  cp -a "$FIX" "$WORK/fixture_saved"
  local rc=0
  "run_$stage" "$out" --threads 1 > "$LOG/$stage.deleted.out" 2>&1 &
  local pid=$!
  sleep "$(awk -v ms="$seconds" 'BEGIN{printf "%.3f", ms * 0.3 / 1000}')"
  rm -f "$input"
  wait "$pid" || rc=$?
  rm -rf "$FIX"
  mv "$WORK/fixture_saved" "$FIX"
  local name
  name=$(basename "$input")
  if crashed $rc; then
    note "$stage" deleted "FAIL: crashed (exit $rc) with $name deleted"
  elif [[ $rc == 0 ]]; then
    if why=$(same_files "$ref" "$out"); then
      note "$stage" deleted "ok: exit 0, $name was read before it went; identical"
    elif grep -q "warn.*$name" "$LOG/$stage.deleted.out"; then
      # A stage that reads its objects as a batch goes on without the missing one, and says so.
      note "$stage" deleted "ok: exit 0 without that object, '$(grep -m1 "$name" "$LOG/$stage.deleted.out" | sed 's/^\[[^]]*\] \[[a-z]*\] *//' | cut -c1-110)'"
    else
      note "$stage" deleted "FAIL: exit 0 without $name, silently: $why"
    fi
  elif grep -q "$name" "$LOG/$stage.deleted.out"; then
    note "$stage" deleted "ok: exit $rc, '$(grep -m1 "$name" "$LOG/$stage.deleted.out" | sed 's/^\[[^]]*\] \[[a-z]*\] *//' | cut -c1-110)'"
  else
    note "$stage" deleted "FAIL: exit $rc without naming $name ($(tail -1 "$LOG/$stage.deleted.out"))"
  fi
}

# As root, the unwritable-folder test runs the stage as nobody, who must be able to run it.
CAN_DROP=1
if [[ $(id -u) == 0 ]] && ! setpriv --reuid=nobody --regid=nogroup --clear-groups \
  test -x "$BIN/gf-datagen" -a -r "$CONFIGS/grippers/franka_panda.json" 2>/dev/null; then
  CAN_DROP=0
fi

# ---- the fixture: three objects, their grasps, clouds and a model ----
echo "faults: fixture in $FIX"
"$BIN/gf-datasets" generate --output "$FIX/objects" --categories box,mug,hammer --per_category 1 \
  --seed 0 > "$LOG/fixture.out" 2>&1
run_datagen "$FIX/grasps" >> "$LOG/fixture.out" 2>&1
run_render "$FIX/observations" >> "$LOG/fixture.out" 2>&1
run_train "$FIX/model" --epochs 1 >> "$LOG/fixture.out" 2>&1

IFS=, read -r -a stage_list <<< "$STAGES"
for stage in "${stage_list[@]}"; do
  declare -F "run_$stage" > /dev/null || { echo "faults.sh: unknown stage '$stage'" >&2; exit 2; }
  echo "faults: $stage"
  start=$(date +%s%N)
  # Every run of a stage writes to the same folder, run/, so that paths recorded in the files
  # (options, provenance) are the same; the uninterrupted run is then moved to ref/.
  "run_$stage" "$WORK/$stage/run" > "$LOG/$stage.ref.out" 2>&1
  ms=$((($(date +%s%N) - start) / 1000000))
  mv "$WORK/$stage/run" "$WORK/$stage/ref"
  echo "  uninterrupted: ${ms} ms"
  fault_kill "$stage" "$ms"
  fault_full "$stage"
  fault_readonly "$stage"
  fault_deleted "$stage" "$ms"
done

{
  echo "| stage | kill -9 x$KILLS, restart | output disk full | output folder not writable | input deleted mid-run |"
  echo "|---|---|---|---|---|"
  for stage in "${stage_list[@]}"; do
    echo "| $stage | ${RESULT[$stage,kill]} | ${RESULT[$stage,full]} | ${RESULT[$stage,readonly]} | ${RESULT[$stage,deleted]} |"
  done
} > "$WORK/faults.md"
cat "$WORK/faults.md"
! grep -q 'FAIL' "$WORK/faults.md"
