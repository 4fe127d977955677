#!/usr/bin/env bash
# The main job: builds the host tools and reruns the paper's comparison in the lockstep SIL:
# schemes (a), (b), (c) on the paper scenario, the Table-3-like table beside the paper's, and
# the Figures 4-17 style plots. Results go to results/<scenario name>/ (OUT=... changes the
# root "results", SCENARIO=... the scenario, e.g. sim_host/scenarios/harder_sea.toml); extra
# arguments go to `auv_sil compare` (e.g. --schemes backstepping). docs/results.md describes
# the folder.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/bootstrap.sh
cmake --preset host > build-configure.log 2>&1 || { cat build-configure.log; exit 1; }
rm -f build-configure.log
cmake --build --preset host --target auv_sil > /dev/null
OUT="${OUT:-results}"
SCENARIO="${SCENARIO:-sim_host/scenarios/paper.toml}"
./build/host/sim_host/auv_sil compare --scenario "$SCENARIO" --out "$OUT" "$@"
