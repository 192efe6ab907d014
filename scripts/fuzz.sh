#!/usr/bin/env bash
# Runs the libFuzzer targets of `make fuzz` (tests/fuzz/readers_fuzz.cc, model_file_fuzz.cc;
# docs/reliability.md): each for a fixed time from seeds the toolchain writes itself (a small object
# set, its grasp and observation files, an ACRONYM-layout grasp file written by h5py, the shipped
# gripper and scene configs, an option file, assimp's sample meshes, a PCD, grasp lists, depth PNGs
# with their camera JSON, and model, VAE and checkpoint files), with an allocation cap of 1 GiB and a 90 s timeout per input. Prints
# a table (reader, inputs run, corpus, contained crashes and hangs, finding) and writes it to
# <work>/fuzz.md; a finding's input is kept in <work>/findings/, a contained one in
# <work>/contained/. Exit status 1 when any target found something.
# Usage: scripts/fuzz.sh [--seconds N] [--readers a,b] [--fuzz_bin DIR] [--bin DIR] [--work DIR]
set -euo pipefail

SECONDS_EACH=60
FUZZ_BIN=build-fuzz/fuzz
BIN=build/bin
WORK=/tmp/gf-fuzz
READERS=grasp_file,observation_file,manifest,gripper,scene,options,object_ply,grasp_list,mesh,cloud,depth_png,camera_json,model_file
while [[ $# -gt 0 ]]; do
  case "$1" in
    --seconds) SECONDS_EACH=$2; shift 2 ;;
    --readers) READERS=$2; shift 2 ;;
    --fuzz_bin) FUZZ_BIN=$2; shift 2 ;;
    --bin) BIN=$2; shift 2 ;;
    --work) WORK=$2; shift 2 ;;
    -h|--help) sed -n '2,10p' "$0"; exit 0 ;;
    *) echo "fuzz.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
ROOT=$(cd "$(dirname "$0")/.." && pwd)
MODELS=/usr/share/assimp/models
rm -rf "$WORK"
mkdir -p "$WORK/seeds" "$WORK/findings"

# ---- seeds, from the toolchain's own outputs and configs ----
data=$WORK/data
"$BIN/gf-datasets" generate --output "$data/objects" --categories box,mug --per_category 1 --seed 0 \
  > "$WORK/seeds.log" 2>&1
"$BIN/gf-datagen" --objects "$data/objects" --output "$data/grasps" --seed 0 --antipodal 40 \
  --random 8 --far 4 --progress false >> "$WORK/seeds.log" 2>&1
"$BIN/gf-datasets" render --objects "$data/objects" --output "$data/observations" --seed 0 \
  --clouds 1 --points 64 --progress false >> "$WORK/seeds.log" 2>&1
"$BIN/gf-datasets" render --objects "$data/objects" --output "$data/depth_views" --seed 0 \
  --clouds 1 --points 64 --depth_png true --object_ids box_000 --progress false >> "$WORK/seeds.log" 2>&1
seed() {  # seed READER FILE [SELECTOR]: a seed file, after a selector byte for multi-format readers
  mkdir -p "$WORK/seeds/$1"
  local to
  to="$WORK/seeds/$1/$(basename "$2")"
  if [[ $# -ge 3 ]]; then
    { printf "\\x$(printf %02x "$3")"; cat "$2"; } > "$to"
  else
    cp "$2" "$to"
  fi
}
for f in "$data"/grasps/*.h5; do seed grasp_file "$f"; done
# An ACRONYM-layout file as ACRONYM's tools write theirs (h5py's types: a str is variable-length, a
# numpy bool an int8 enum): ACRONYM's fields of our box file, the labels as bools, 32 grasps.
/usr/bin/python3 - "$data/grasps" "$data/acronym_box.h5" <<'PY'
import glob, sys
import h5py, numpy as np
src = h5py.File(sorted(glob.glob(sys.argv[1] + "/box*.h5"))[0], "r")
with h5py.File(sys.argv[2], "w") as out:
    for name in ("object/com", "object/density", "object/friction", "object/inertia", "object/mass",
                 "object/scale", "object/volume", "gripper/configuration"):
        out[name] = src[name][()]
    out["object/file"] = "meshes/Box/acronym_box.obj"
    out["gripper/type"] = "panda"
    out["grasps/transforms"] = src["grasps/transforms"][:32]
    out["grasps/qualities/flex/object_in_gripper"] = \
        src["grasps/qualities/flex/object_in_gripper"][:32].astype(bool)
PY
seed grasp_file "$data/acronym_box.h5"
for f in "$data"/observations/*.h5; do seed observation_file "$f"; done
for f in "$data"/depth_views/depth/*_v0.png; do seed depth_png "$f"; done
for f in "$data"/depth_views/depth/*_v0.json; do seed camera_json "$f"; done
seed manifest "$data/objects/manifest.json"
for f in "$data"/objects/meshes/*.ply; do seed object_ply "$f"; done
for f in "$ROOT"/configs/grippers/*.json; do seed gripper "$f"; done
for f in "$ROOT"/configs/scenes/*.json; do seed scene "$f"; done
printf '{"flag": true, "count": 3, "big": -5, "seed": 7, "step": 0.5, "name": "x", "list": ["a", "b"]}\n' \
  > "$data/options.json"
seed options "$data/options.json"
pose='1 0 0 0.1 0 1 0 0 0 0 1 0.2 0 0 0 1'
printf '# T_obj_grasp, row-major\n%s\n%s\n' "$pose" "$pose" > "$data/grasps.csv"
printf '{"grasps": [[[1,0,0,0.1],[0,1,0,0],[0,0,1,0.2],[0,0,0,1]]]}\n' > "$data/grasps.json"
seed grasp_list "$data/grasps.csv" 0
seed grasp_list "$data/grasps.json" 1
# readers_fuzz.cc's extension order: mesh .obj .ply .stl .off .glb; cloud .pcd .ply
seed mesh "$MODELS/OBJ/box.obj" 0
seed mesh "$MODELS/PLY/cube.ply" 1
seed mesh "$MODELS/STL/Spider_binary.stl" 2
seed mesh "$MODELS/OFF/Cube.off" 3
seed mesh "$MODELS/glTF2/BoxTextured-glTF-Binary/BoxTextured.glb" 4
{
  echo "# .PCD v0.7 - Point Cloud Data file format"
  echo "VERSION 0.7"; echo "FIELDS x y z label"; echo "SIZE 4 4 4 4"; echo "TYPE F F F I"
  echo "COUNT 1 1 1 1"; echo "WIDTH 8"; echo "HEIGHT 1"; echo "VIEWPOINT 0 0 0 1 0 0 0"
  echo "POINTS 8"; echo "DATA ascii"
  for i in 0 1 2 3 4 5 6 7; do echo "0.0$i 0.01 0.02 $((i % 2))"; done
} > "$data/cloud.pcd"
seed cloud "$data/cloud.pcd" 0
seed cloud "$MODELS/PLY/cube.ply" 1
# Model files (stability, VAE, checkpoint, each after its selector byte), written by the target
# with the project's own writers for a network it knows (model_file_fuzz.cc).
if [[ ",$READERS," == *,model_file,* ]]; then
  mkdir -p "$WORK/seeds/model_file"
  GF_FUZZ_WRITE_SEEDS=$WORK/seeds/model_file "$FUZZ_BIN/gf_fuzz_model_file" >> "$WORK/seeds.log" 2>&1
fi

# ---- the runs ----
export ASAN_OPTIONS=detect_leaks=1:suppressions=$ROOT/scripts/sanitize/asan.supp
export LSAN_OPTIONS=suppressions=$ROOT/scripts/sanitize/lsan.supp
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1:suppressions=$ROOT/scripts/sanitize/ubsan.supp
found=0
{
  echo "| reader | seeds | inputs run in ${SECONDS_EACH} s | corpus at the end | contained in the child: crashes, sanitizer reports, allocations above 1 GiB / hangs | finding |"
  echo "|---|---|---|---|---|---|"
} > "$WORK/fuzz.md"
IFS=, read -r -a readers <<< "$READERS"
for reader in "${readers[@]}"; do
  target=$FUZZ_BIN/gf_fuzz_$reader
  [[ -x $target ]] || { echo "fuzz.sh: $target not found (make fuzz builds it)" >&2; exit 2; }
  corpus=$WORK/corpus/$reader
  mkdir -p "$corpus"
  cp "$WORK/seeds/$reader"/* "$corpus/"
  seeds=$(ls "$WORK/seeds/$reader" | wc -l)
  echo "fuzz: $reader for ${SECONDS_EACH} s"
  rc=0
  # Inputs a child process contained are kept too (tests/fuzz/contained.h), to rerun in a normal build.
  mkdir -p "$WORK/contained/$reader"
  export GF_FUZZ_KEEP_CONTAINED=$WORK/contained/$reader
  # -timeout above the HDF5 readers' own 60 s child-process limit, which contains their hangs.
  "$target" "$corpus" -max_total_time="$SECONDS_EACH" -timeout=90 -rss_limit_mb=2048 \
    -malloc_limit_mb=1024 -print_final_stats=1 -artifact_prefix="$WORK/findings/$reader-" \
    > "$WORK/$reader.log" 2>&1 || rc=$?
  runs=$(grep -m1 'stat::number_of_executed_units' "$WORK/$reader.log" | awk '{print $2}' || true)
  finding=none
  if [[ $rc != 0 ]]; then
    found=1
    finding="exit $rc: $(grep -m1 -E 'ERROR: (AddressSanitizer|libFuzzer|LeakSanitizer)|runtime error|SUMMARY' \
      "$WORK/$reader.log" | cut -c1-120) ($(ls "$WORK/findings" | grep "^$reader-" | head -1))"
  fi
  crashes=$(grep -c -E 'gf-fuzz contained: .*(the reader crashed|ended without a result)' \
    "$WORK/$reader.log" || true)
  hangs=$(grep -c 'gf-fuzz contained: .*did not finish within' "$WORK/$reader.log" || true)
  echo "| $reader | $seeds | ${runs:-?} | $(ls "$corpus" | wc -l) | $crashes / $hangs | $finding |" \
    >> "$WORK/fuzz.md"
done
cat "$WORK/fuzz.md"
exit $found
