#!/bin/sh
# Regenerates docs/results.md's per-scenario tables: runs `auv_sil compare` on each named
# scenario (one at a time, niced) and replaces its table between the markers
# <!-- table:NAME --> ... <!-- /table:NAME --> with the measured rows. The paper and the
# harder sea also get their Figures 4-17 copied to docs/figures/<name>/; the mission
# scenarios their top views (docs/figures/missions/). Needs build/host/sim_host/auv_sil
# (cmake --build --preset host --target auv_sil).
#   sh scripts/results_tables.sh [RESULTS_DIR [SCENARIO...]]   (default: results, all below)
set -eu
OUT=${1:-results}
[ $# -gt 0 ] && shift
SCENARIOS=${*:-paper harder_sea hexagon6 cube8 pure_current paper_5x_disturbance \
paper_table2_weights lawnmower4 waypoint_diamond_to_line fleet_lost_rejoin}
SIL=build/host/sim_host/auv_sil
mkdir -p "$OUT"
for s in $SCENARIOS; do
  case $s in
    paper | harder_sea) args="--schemes backstepping" ;;
    lawnmower4 | waypoint_diamond_to_line | fleet_lost_rejoin) args="--no-plots" ;;
    *) args="--schemes backstepping --no-plots" ;;
  esac
  # shellcheck disable=SC2086
  nice "$SIL" compare -s "sim_host/scenarios/$s.toml" -o "$OUT" $args > "$OUT/$s.log" 2>&1 ||
    { echo "results_tables.sh: auv_sil compare failed on $s (log: $OUT/$s.log)" >&2; exit 1; }
  case $s in
    paper | harder_sea) mkdir -p "docs/figures/$s" && cp "$OUT/$s"/figures/*.png "docs/figures/$s/" ;;
    lawnmower4 | waypoint_diamond_to_line | fleet_lost_rejoin)
      mkdir -p docs/figures/missions
      /usr/bin/python3 scripts/plot_topview.py "$OUT/$s" "docs/figures/missions/${s}_topview.png" ;;
  esac
  /usr/bin/python3 - "$s" "$OUT/$s/table.md" docs/results.md <<'PY'
import re, sys
name, table, doc = sys.argv[1:]
text = open(doc).read()
rows = "\n".join(l for l in open(table).read().splitlines() if l.startswith("|"))
pat = re.compile(r"(<!-- table:%s -->\n)(?:.*?\n)?(<!-- /table:%s -->)" % (name, name), re.S)
if not pat.search(text):
    sys.exit("results_tables.sh: no <!-- table:%s --> markers in %s" % (name, doc))
open(doc, "w").write(pat.sub(lambda m: m.group(1) + rows + "\n" + m.group(2), text))
PY
  echo "results_tables.sh: $s done"
done
echo "commit: $(git rev-parse --short HEAD)"
