#!/bin/sh
# Regenerates docs/results.md's missions section: runs the three mission scenarios under
# (a), (b), (c) (`auv_sil compare`, one at a time), draws their top views into
# docs/figures/missions/ and replaces each table between its markers
# (<!-- table:NAME --> ... <!-- /table:NAME -->) with the measured one. Needs
# build/host/sim_host/auv_sil (cmake --build --preset host --target auv_sil).
#   sh scripts/missions_results.sh [RESULTS_DIR]      (default: results)
set -eu
OUT=${1:-results}
SIL=build/host/sim_host/auv_sil
mkdir -p docs/figures/missions "$OUT"
for s in lawnmower4 waypoint_diamond_to_line fleet_lost_rejoin; do
  nice "$SIL" compare -s "sim_host/scenarios/$s.toml" -o "$OUT" --no-plots > "$OUT/$s.log" 2>&1
  /usr/bin/python3 scripts/plot_topview.py "$OUT/$s" "docs/figures/missions/${s}_topview.png"
  /usr/bin/python3 - "$s" "$OUT/$s/table.md" docs/results.md <<'PY'
import re, sys
name, table, doc = sys.argv[1:]
text = open(doc).read()
rows = "\n".join(l for l in open(table).read().splitlines() if l.startswith("|"))
pat = re.compile(r"(<!-- table:%s -->\n)(?:.*?\n)?(<!-- /table:%s -->)" % (name, name), re.S)
if not pat.search(text):
    sys.exit("missions_results.sh: no <!-- table:%s --> markers in %s" % (name, doc))
open(doc, "w").write(pat.sub(lambda m: m.group(1) + rows + "\n" + m.group(2), text))
PY
done
echo "commit: $(git rev-parse --short HEAD)"
