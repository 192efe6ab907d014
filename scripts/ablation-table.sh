#!/usr/bin/env bash
# The ablation table of `make ablations`: one row per variant, from the variant's model folder
# (metrics.csv, last epoch) and its sim-protocol report (outcomes.csv), as markdown on stdout.
#   scripts/ablation-table.sh ABLATION_DIR VARIANT=MODEL_DIR [VARIANT=MODEL_DIR ...]
# ABLATION_DIR/<variant>/outcomes.csv must exist for every variant.
set -euo pipefail
dir=${1:?usage: ablation-table.sh ABLATION_DIR VARIANT=MODEL_DIR ...}
shift
echo "| variant | held-out bal. acc | hard-neg. TNR at TPR 0.8 | local-set AUC | grasps | Base stable | S stable | objects S lowers / raises |"
echo "|---|---|---|---|---|---|---|---|"
for pair in "$@"; do
  variant=${pair%%=*}
  model=${pair#*=}
  outcomes=$dir/$variant/outcomes.csv
  metrics=$model/metrics.csv
  for f in "$outcomes" "$metrics"; do
    [[ -f "$f" ]] || { echo "ablation-table: $variant: $f does not exist" >&2; exit 1; }
  done
  # metrics.csv: the columns by name, the last epoch's row.
  classifier=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) col[$i] = i; next }
    { b = $col["balanced_accuracy"]; t = (col["hard_tnr_at_tpr80"] ? $col["hard_tnr_at_tpr80"] : "–");
      l = (col["local_auc"] ? $col["local_auc"] : "–") }
    END { printf "%s | %s | %s", b, t, l }' "$metrics")
  # outcomes.csv: stable counts of Base and S per object of the sim protocol.
  grasps=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) col[$i] = i; next }
    $col["protocol"] == "sim" && ($col["method"] == "Base" || $col["method"] == "S") {
      key = $col["object"]; m = $col["method"]; n[m]++; k[m] += $col["stable"]; per[key, m] += $col["stable"]; objects[key] = 1 }
    END {
      lowered = 0; raised = 0
      for (o in objects) { if (per[o, "S"] < per[o, "Base"]) lowered++; if (per[o, "S"] > per[o, "Base"]) raised++ }
      if (n["S"] == 0) { print "no S rows" > "/dev/stderr"; exit 1 }
      printf "%d | %.1f %% (%d) | %.1f %% (%d) | %d / %d", n["S"], 100 * k["Base"] / n["Base"], k["Base"],
             100 * k["S"] / n["S"], k["S"], lowered, raised }' "$outcomes")
  echo "| $variant | $classifier | $grasps |"
done
