#!/usr/bin/env bash
# Imports the curated real meshes of a list (configs/objects/assimp_real_meshes.tsv) into one object
# set: each row is imported on its own (its size and split), so one bad file is reported and the
# others go on. The set is written as OUTPUT.partial and renamed to OUTPUT when every row imported;
# otherwise the exit status is 1 and OUTPUT.partial holds what did.
#   scripts/import-real-meshes.sh LIST OUTPUT [GF_DATASETS] [MODELS_DIR]
set -uo pipefail
list=${1:?usage: import-real-meshes.sh LIST OUTPUT [GF_DATASETS] [MODELS_DIR]}
output=${2:?usage: import-real-meshes.sh LIST OUTPUT [GF_DATASETS] [MODELS_DIR]}
tool=${3:-build/bin/gf-datasets}
models=${4:-/usr/share/assimp/models}
staging=$(mktemp -d)
trap 'rm -rf "$staging"' EXIT
# Built under a temporary name and renamed when every row imported: no half set under OUTPUT.
final=$output
output=$output.partial
rm -rf "$output"
failed=0
line_number=0
while IFS=$'\t' read -r id file size split rest; do
  line_number=$((line_number + 1))
  [[ -z "$id" || "$id" == \#* ]] && continue
  if [[ -z "$file" || -z "$size" || -z "$split" || -n "${rest:-}" ]]; then
    echo "import-real-meshes: $list line $line_number: expected 4 tab-separated fields (id file size_m split)" >&2
    failed=1
    continue
  fi
  if [[ ! -f "$models/$file" ]]; then
    echo "import-real-meshes: $list line $line_number: $models/$file does not exist (install assimp-testmodels)" >&2
    failed=1
    continue
  fi
  # The file's name below the staging folder becomes the object id.
  mkdir -p "$staging/$id"
  ln -s "$models/$file" "$staging/$id/$id.${file##*.}"
  if ! "$tool" import --input "$staging/$id" --output "$output" --category "$id" --target_size "$size" \
      --recenter true --split "$split"; then
    echo "import-real-meshes: $id ($file) was not imported" >&2
    failed=1
  fi
  # Each row's import overwrites import_report.json: keep every row's.
  mkdir -p "$output/import_reports"
  if [[ -f "$output/import_report.json" ]]; then
    cp "$output/import_report.json" "$output/import_reports/$id.json"
  fi
done < "$list"
if [[ $failed != 0 ]]; then
  echo "import-real-meshes: not every row imported; what did is in $output" >&2
  exit 1
fi
rm -rf "$final"
mv "$output" "$final"
