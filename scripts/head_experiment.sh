#!/usr/bin/env bash
# What the point-track head buys (issue 16, docs/benchmarks.md "With and without the point head"): for each task,
# scripted demonstrations from randomised initial states, policies trained with and without the head for several
# training seeds (same steps, batches and data), each rolled out closed-loop; prints a Markdown table of success
# rates (mean over seeds, each with its 95 % interval) and the training time per step. Resumable: every output
# folder that is complete is kept. Usage:
#   scripts/head_experiment.sh OUT [DEMOS [STEPS [EPISODES [SEEDS]]]]   (defaults 20 demos, 1000 steps, 20 episodes,
#                                                                        seeds "0 1 2")
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
p4d=${P4D:-$root/build/annotate/p4d}
out=$1
demos=${2:-20}
steps=${3:-1000}
episodes=${4:-20}
seeds=${5:-0 1 2}
threads=${P4D_THREADS:-1}
scenes=$root/samples/scenes
mkdir -p "$out"
declare -A cube=([tabletop_pick]="-0.1 0 0.25" [drawer_open]="-0.05 0 0.25")
for task in tabletop_pick drawer_open; do
  # shellcheck disable=SC2086
  [ -f "$out/$task/demos/index.json" ] || "$p4d" simulate demos "$scenes/$task.xml" "$scenes/${task}_task.yaml" \
    --count "$demos" --seed 100 --cube-center-m ${cube[$task]} -o "$out/$task/demos" >/dev/null
  for seed in $seeds; do
    for variant in head base; do
      flags=()
      [ "$variant" = base ] && flags=(--no-point-head)
      run=$out/$task/$variant-$seed
      [ -f "$run/summary.json" ] || "$p4d" train "$out/$task/demos/index.json" --steps "$steps" --seed "$seed" \
        --threads "$threads" "${flags[@]}" -o "$run" >/dev/null 2>&1
      [ -f "$run/rollout/rollouts.json" ] || "$p4d" rollout "$run/policy.pt" "$scenes/$task.xml" \
        "$scenes/${task}_task.yaml" --episodes "$episodes" --seed 7 --threads "$threads" --video-episodes 2 \
        -o "$run/rollout" >/dev/null 2>&1
    done
  done
done
/usr/bin/python3 - "$out" "$seeds" <<'PY'
import json, sys
out, seeds = sys.argv[1], sys.argv[2].split()
print("| task | policy | success per seed (95 % interval) | mean success | validation action L1 | "
      "validation point L1 / zero predictor | ms per step |")
print("|---|---|---|---|---|---|---|")
for task in ("tabletop_pick", "drawer_open"):
    for variant, name in (("head", "with the point head"), ("base", "without (baseline)")):
        rates, cells, val_action, val_point, ms = [], [], [], [], []
        for seed in seeds:
            r = json.load(open(f"{out}/{task}/{variant}-{seed}/rollout/rollouts.json"))
            s = json.load(open(f"{out}/{task}/{variant}-{seed}/summary.json"))["summary"]
            rates.append(r["success_rate"])
            lo, hi = r["success_rate_ci95"]
            cells.append(f"{100 * r['success_rate']:.0f} ({100 * lo:.0f}-{100 * hi:.0f})")
            val_action.append(s["validation_action_loss"])
            if variant == "head":
                val_point.append((s["validation_point_loss"], s["validation_zero_point_loss"]))
            ms.append(s["ms_per_step"])
        point = " / ".join(f"{sum(v[i] for v in val_point) / len(val_point):.3f}" for i in (0, 1)) if val_point else "-"
        print(f"| {task} | {name} | {', '.join(cells)} | **{100 * sum(rates) / len(rates):.0f} %** | "
              f"{sum(val_action) / len(val_action):.3f} | {point} | {sum(ms) / len(ms):.0f} |")
PY
