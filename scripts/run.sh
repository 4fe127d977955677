#!/usr/bin/env bash
# The main job: builds the host tools and runs the paper scenario in the lockstep SIL.
# Results go to results/paper/ (override with OUT=...); extra arguments go to auv_sil.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/bootstrap.sh
cmake --preset host > build-configure.log 2>&1 || { cat build-configure.log; exit 1; }
rm -f build-configure.log
cmake --build --preset host --target auv_sil > /dev/null
OUT="${OUT:-results/paper}"
./build/host/sim_host/auv_sil --scenario sim_host/scenarios/paper.toml --out "$OUT" "$@"
