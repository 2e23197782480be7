#!/usr/bin/env bash
# Checks that plan_legs.cpp's collision model gives the same answers as skyrelay's
# World::is_point_free / World::is_segment_free on random and close-call queries, in the paper
# scene and in a scene of yawed boxes, a wall and cylinders. Exit 0 when every disagreement
# (if any) lies within 1e-6 m of the boundary of the free set; 1 otherwise.
# Usage: bench/ompl/compare.sh [OUT_DIR]   (from anywhere; default OUT_DIR target/ompl/checks)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
out=${1:-$root/target/ompl/checks}
bin=$("$here/build.sh")
(cd "$root" && cargo run --quiet --release --example plan_bench -- --export-checks "$out")
status=0
for scene in paper mixed; do
  "$bin" "$out/$scene.txt" check "$out/${scene}_queries.txt" || status=1
done
if [ "$status" -eq 0 ]; then echo "compare: collision models agree"; else echo "compare: MISMATCHES (see above)"; fi
exit "$status"
