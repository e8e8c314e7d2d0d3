#!/usr/bin/env bash
# What the point-track head buys (issue 16, docs/benchmarks.md "With and without the point head"): for each task,
# scripted demonstrations from randomised initial states, policies trained with and without the head for several
# training seeds (same steps, batches and data), each rolled out closed-loop; prints a Markdown table of success
# rates (mean over seeds, each with its 95 % interval) and the training time per step. With MATCHED=K (e.g. 3, the
# head's cost per step) a third policy per seed is trained without the head for K times the steps: the baseline
# given the head's training compute; with OMEGA=W one more per seed is trained with the head at ω_pt = W (folder
# omega<W without the dot); TASKS picks the tasks (default both). Resumable: every output folder that is complete is kept. Usage:
#   [MATCHED=K] [OMEGA=W] [TASKS="tabletop_pick drawer_open"] scripts/head_experiment.sh OUT [DEMOS [STEPS [EPISODES [SEEDS]]]]
#   (defaults 20 demos, 1000 steps, 20 episodes, seeds "0 1 2")
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
p4d=${P4D:-$root/build/annotate/p4d}
out=$1
demos=${2:-20}
steps=${3:-1000}
episodes=${4:-20}
seeds=${5:-0 1 2}
threads=${P4D_THREADS:-1}
matched=${MATCHED:-0}
read -r -a demo_flags <<<"${DEMO_FLAGS:-}"  # extra flags for p4d simulate demos (e.g. a smaller render in tests)
variants="head base"
[ "$matched" -gt 0 ] && variants+=" long"
omega=${OMEGA:-}
[ -n "$omega" ] && variants+=" omega${omega//./}"
scenes=$root/samples/scenes
mkdir -p "$out"
declare -A cube=([tabletop_pick]="-0.1 0 0.25" [drawer_open]="-0.05 0 0.25")
tasks=${TASKS:-tabletop_pick drawer_open}
for task in $tasks; do
  # shellcheck disable=SC2086
  [ -f "$out/$task/demos/index.json" ] || "$p4d" simulate demos "$scenes/$task.xml" "$scenes/${task}_task.yaml" \
    --count "$demos" --seed 100 --cube-center-m ${cube[$task]} "${demo_flags[@]}" -o "$out/$task/demos" >/dev/null
  for seed in $seeds; do
    for variant in $variants; do
      flags=()
      run_steps=$steps
      case $variant in
        base | long) flags=(--no-point-head) ;;
        omega*) flags=(--point-loss-weight "$omega") ;;
      esac
      [ "$variant" = long ] && run_steps=$((steps * matched))
      run=$out/$task/$variant-$seed
      [ -f "$run/summary.json" ] || "$p4d" train "$out/$task/demos/index.json" --steps "$run_steps" --seed "$seed" \
        --threads "$threads" "${flags[@]}" -o "$run" >/dev/null 2>&1
      [ -f "$run/rollout/rollouts.json" ] || "$p4d" rollout "$run/policy.pt" "$scenes/$task.xml" \
        "$scenes/${task}_task.yaml" --episodes "$episodes" --seed 7 --threads "$threads" --video-episodes 2 \
        -o "$run/rollout" >/dev/null 2>&1
    done
  done
done
/usr/bin/python3 - "$out" "$seeds" "$matched" "$omega" "$tasks" <<'PY'
import json, math, sys
out, seeds, matched, omega, tasks = sys.argv[1], sys.argv[2].split(), int(sys.argv[3]), sys.argv[4], sys.argv[5].split()
def wilson(k, n, z=1.959964):  # the 95 % interval p4d rollout reports, here over all seeds' episodes
    c = (k + z * z / 2) / (n + z * z)
    h = z * math.sqrt(k * (n - k) / n + z * z / 4) / (n + z * z)
    return max(0.0, c - h), min(1.0, c + h)
def mean(values, digits=3):
    values = [v for v in values if v is not None]  # None: no validation split (too few demonstrations)
    return f"{sum(values) / len(values):.{digits}f}" if values else "-"
variants = [("head", "with the point head"), ("base", "without (baseline)")]
if matched:
    variants.append(("long", f"without, {matched}x the steps"))
if omega:
    variants.append(("omega" + omega.replace(".", ""), f"with the head, ω_pt = {omega}"))
print("| task | policy | success per seed (95 % interval) | all episodes (95 % interval) | episodes with a grasp | "
      "validation action L1 | validation point L1 / zero predictor | ms per step |")
print("|---|---|---|---|---|---|---|---|")
for task in tasks:
    for variant, name in variants:
        successes, trials, grasped, cells, val_action, val_point, ms = 0, 0, 0, [], [], [], []
        for seed in seeds:
            r = json.load(open(f"{out}/{task}/{variant}-{seed}/rollout/rollouts.json"))
            s = json.load(open(f"{out}/{task}/{variant}-{seed}/summary.json"))["summary"]
            successes += r["successes"]
            trials += r["episodes_run"]
            grasped += sum(e["grasps"] > 0 for e in r["episodes"])
            lo, hi = r["success_rate_ci95"]
            cells.append(f"{100 * r['success_rate']:.0f} ({100 * lo:.0f}-{100 * hi:.0f})")
            val_action.append(s["validation_action_loss"])
            if variant.startswith("head") or variant.startswith("omega"):
                val_point.append((s["validation_point_loss"], s["validation_zero_point_loss"]))
            ms.append(s["ms_per_step"])
        point = " / ".join(mean([v[i] for v in val_point]) for i in (0, 1)) if val_point else "-"
        lo, hi = wilson(successes, trials)
        print(f"| {task} | {name} | {', '.join(cells)} | **{100 * successes / trials:.0f} %** ({100 * lo:.0f}-"
              f"{100 * hi:.0f}) | {grasped} / {trials} | {mean(val_action)} | {point} | {mean(ms, 0)} |")
PY
