#!/usr/bin/env bash
# Builds the OMPL reference planner (needs Debian's libompl-dev: `apt-get install libompl-dev`).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
out=${1:-$here/../../target/ompl}
mkdir -p "$out"
g++ -O2 -std=c++17 -I/usr/include/ompl-1.5 -I/usr/include/eigen3 "$here/plan_legs.cpp" -lompl -o "$out/plan_legs"
echo "$out/plan_legs"
