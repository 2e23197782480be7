#!/usr/bin/env bash
# Runs the OMPL side of the benchmark on the paper scene: every configuration twice (the machine
# is shared and noisy), keeping for each configuration the run with the lower median time, and
# prints one table row per configuration.
# Usage: bench/ompl/run.sh [SEEDS]   (default 50; needs python3)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
seeds=${1:-50}
out=$root/target/ompl
bin=$("$here/build.sh")
(cd "$root" && cargo run --quiet --release --example plan_bench -- --export-ompl "$out/paper.txt")
configs=(
  "rrt"
  "rrt --goal-bias 0"
  "rrt --simplify"
  "rrt-connect"
  "rrt-connect --simplify"
  "rrt-star --time 0.01"
  "rrt-star --time 0.02"
  "rrt-star --time 0.05"
  "rrt-star --time 0.1"
  "rrt-star --time 0.02 --simplify"
  "rrt-star --time 0.01 --informed"
  "rrt-star --time 0.02 --informed"
  "rrt-star --time 0.05 --informed"
  "rrt-star --time 0.1 --informed"
  "rrt-star --time 0.02 --informed --simplify"
)
summarise() {
  python3 - "$@" <<'PY'
import statistics, sys
label, files = sys.argv[1], sys.argv[2:]
best = None
for f in files:
    rows = [l.split() for l in open(f) if l.startswith("seed ")]
    times = [float(r[3]) for r in rows]
    lengths = [float(r[5]) for r in rows if r[7].split("/")[0] == r[7].split("/")[1]]
    legs = sum(int(r[7].split("/")[0]) for r in rows)
    all_legs = sum(int(r[7].split("/")[1]) for r in rows)
    full = len(lengths)
    med = statistics.median(times)
    if best is None or med < best[0]:
        best = (med, min(times), max(times),
                statistics.median(lengths) if lengths else float("nan"),
                min(lengths) if lengths else float("nan"), full, len(rows), legs, all_legs)
m, t0, t1, lm, l0, full, n, legs, all_legs = best
print(f"{label:<44} {m:9.3f} {t0:9.3f} {t1:9.3f}   {lm:8.2f} {l0:8.2f}   {full:>3}/{n:<3} {legs:>4}/{all_legs}")
PY
}
echo "OMPL $(dpkg-query -W -f='${Version}' libompl-dev 2>/dev/null || echo '?'), $seeds seeds, $(date -u +%F), best of 2 runs per row"
printf '%-44s %9s %9s %9s   %8s %8s   %7s %9s\n' "planner" "med ms" "min ms" "max ms" "med m" "min m" "seeds" "legs"
for c in "${configs[@]}"; do
  for run in 1 2; do
    read -r planner opts <<< "$c"
    # shellcheck disable=SC2086
    "$bin" "$out/paper.txt" "$planner" "$seeds" $opts > "$out/run$run.txt"
  done
  summarise "$c" "$out/run1.txt" "$out/run2.txt"
done
