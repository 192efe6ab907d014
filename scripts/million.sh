#!/usr/bin/env bash
# make million: a million labelled grasp candidates on this machine, and a kill -9 in the middle.
#
# 1. gf-datasets generate: --per_category objects of each of the 10 categories (41: 410, of which a
#    few may fail the watertightness check; the rest go on).
# 2. gf-datagen over them (antipodal + random + far candidates per object: 2,500 by default, so
#    1,000,000 in all), timed, its peak resident memory read from /proc (VmHWM), the files' sizes.
# 3. Unless --no_restart: the same gf-datagen into a second folder, killed with SIGKILL after half of
#    run 2's time, started again with the same command, and every <id>.h5 compared with cmp.
# Prints a summary (and writes it to <runs>/summary.md); exits 1 if a file differs or a run fails.
set -euo pipefail

usage() {
  cat <<'EOF'
usage: scripts/million.sh [--bin build/bin] [--runs runs/million] [--per_category 41]
                          [--antipodal 2000] [--random 450] [--far 50] [--threads 0] [--no_restart]
Labels (per_category x 10) objects x (antipodal + random + far) candidates with gf-datagen, reports
time, rate, peak memory and file sizes, then checks that a run killed with -9 halfway and restarted
ends byte-identical (skip with --no_restart). Existing output folders are removed first.
EOF
}

BIN=build/bin RUNS=runs/million PER_CATEGORY=41 ANTIPODAL=2000 RANDOM_N=450 FAR=50 THREADS=0
RESTART=1
while [[ $# -gt 0 ]]; do
  case $1 in
    --bin) BIN=$2; shift 2 ;;
    --runs) RUNS=$2; shift 2 ;;
    --per_category) PER_CATEGORY=$2; shift 2 ;;
    --antipodal) ANTIPODAL=$2; shift 2 ;;
    --random) RANDOM_N=$2; shift 2 ;;
    --far) FAR=$2; shift 2 ;;
    --threads) THREADS=$2; shift 2 ;;
    --no_restart) RESTART=0; shift ;;
    -h|--help) usage; exit 0 ;;
    *) echo "million: unknown argument '$1'" >&2; usage >&2; exit 2 ;;
  esac
done
for tool in gf-datasets gf-datagen; do
  [[ -x $BIN/$tool ]] || { echo "million: $BIN/$tool not found (make build first)" >&2; exit 1; }
done

say() { echo "[million $(date +%H:%M:%S)] $*"; }
LOAD_BEFORE=$(cut -d' ' -f1-3 /proc/loadavg)
mkdir -p "$RUNS"
rm -rf "$RUNS/objects" "$RUNS/grasps" "$RUNS/grasps_restarted"

DATAGEN=(--objects "$RUNS/objects" --seed 0 --antipodal "$ANTIPODAL" --random "$RANDOM_N"
  --far "$FAR" --threads "$THREADS" --progress=false)

# Runs a command in the background, samples its peak resident memory (VmHWM only grows, so the last
# sample before it exits is the peak); sets SECONDS_TAKEN and PEAK_KB, returns the command's status.
run_measured() {
  local log=$1; shift
  local start pid status=0
  start=$(date +%s.%N)
  "$@" > "$log" 2>&1 &
  pid=$!
  PEAK_KB=0
  while kill -0 "$pid" 2>/dev/null; do
    local kb
    kb=$(awk '/^VmHWM:/ { print $2 }' "/proc/$pid/status" 2>/dev/null || true)
    [[ -n $kb && $kb -gt $PEAK_KB ]] && PEAK_KB=$kb
    sleep 0.2
  done
  wait "$pid" || status=$?
  SECONDS_TAKEN=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
  return $status
}

say "generating $((PER_CATEGORY * 10)) objects"
# gf-datasets exits 1 when an object fails (and lists it) but writes the others: go on with those.
run_measured "$RUNS/generate.log" "$BIN/gf-datasets" generate --output "$RUNS/objects" \
  --per_category "$PER_CATEGORY" --seed 0 || true
[[ -f $RUNS/objects/manifest.json ]] || { cat "$RUNS/generate.log" >&2; exit 1; }
GEN_S=$SECONDS_TAKEN
OBJECTS=$(ls "$RUNS/objects/meshes" | wc -l)
GEN_FAILED=$(grep -c "failed: " "$RUNS/generate.log" || true)
say "generated $OBJECTS objects in ${GEN_S%.*} s ($GEN_FAILED failed: see $RUNS/generate.log)"

say "labelling $OBJECTS x $((ANTIPODAL + RANDOM_N + FAR)) candidates"
run_measured "$RUNS/datagen.log" "$BIN/gf-datagen" "${DATAGEN[@]}" --output "$RUNS/grasps" ||
  { tail -20 "$RUNS/datagen.log" >&2; exit 1; }
DATAGEN_S=$SECONDS_TAKEN DATAGEN_PEAK_KB=$PEAK_KB
# gf-datagen's count line: "N candidates, M simulated, P positive (...)" (datagen/datagen.cc).
SUMMARY_LINE=$(grep -E " candidates, [0-9]+ simulated" "$RUNS/datagen.log" | tail -1 | sed 's/^.*\] *//' || true)
FILES=$(ls "$RUNS/grasps"/*.h5 | wc -l)
BYTES=$(du -cb "$RUNS/grasps"/*.h5 | tail -1 | cut -f1)
say "labelled in ${DATAGEN_S%.*} s, peak RSS $((DATAGEN_PEAK_KB / 1024)) MB, $FILES files, $((BYTES / 1000000)) MB"
say "$SUMMARY_LINE"

RESTART_RESULT="not run (--no_restart)"
if [[ $RESTART -eq 1 ]]; then
  HALF=$(awk -v s="$DATAGEN_S" 'BEGIN { printf "%d", s / 2 }')
  say "restart check: the same run into grasps_restarted, killed with -9 after $HALF s"
  "$BIN/gf-datagen" "${DATAGEN[@]}" --output "$RUNS/grasps_restarted" > "$RUNS/datagen_killed.log" 2>&1 &
  pid=$!
  sleep "$HALF"
  kill -KILL "$pid" 2>/dev/null || { echo "million: the run ended before the kill" >&2; exit 1; }
  wait "$pid" 2>/dev/null || true
  DONE_BEFORE=$(ls "$RUNS/grasps_restarted"/*.h5 2>/dev/null | wc -l)
  say "killed with $DONE_BEFORE of $FILES objects finished; restarting"
  run_measured "$RUNS/datagen_resumed.log" "$BIN/gf-datagen" "${DATAGEN[@]}" \
    --output "$RUNS/grasps_restarted" || { tail -20 "$RUNS/datagen_resumed.log" >&2; exit 1; }
  RESUMED_S=$SECONDS_TAKEN
  differ=0
  for f in "$RUNS/grasps"/*.h5; do
    cmp -s "$f" "$RUNS/grasps_restarted/$(basename "$f")" || { echo "differs: $(basename "$f")" >&2; differ=$((differ + 1)); }
  done
  [[ $(ls "$RUNS/grasps_restarted"/*.h5 | wc -l) -eq $FILES ]] || { echo "million: file counts differ" >&2; differ=$((differ + 1)); }
  [[ $differ -eq 0 ]] || { echo "million: $differ files differ after the restart" >&2; exit 1; }
  RESTART_RESULT="killed with -9 after $HALF s ($DONE_BEFORE of $FILES objects finished), resumed in ${RESUMED_S%.*} s: all $FILES files byte-identical"
  say "$RESTART_RESULT"
fi

{
  echo "# make million ($(date -u +%Y-%m-%d), $(nproc) cores, load average before: $LOAD_BEFORE)"
  echo "- objects: $OBJECTS ($PER_CATEGORY per category, $GEN_FAILED failed to generate), in ${GEN_S%.*} s"
  echo "- candidates per object: $ANTIPODAL antipodal + $RANDOM_N random + $FAR far"
  echo "- gf-datagen: ${DATAGEN_S%.*} s, peak RSS $((DATAGEN_PEAK_KB / 1024)) MB"
  echo "- $SUMMARY_LINE"
  echo "- grasp files: $FILES, $((BYTES / 1000000)) MB"
  echo "- restart: $RESTART_RESULT"
} | tee "$RUNS/summary.md"
