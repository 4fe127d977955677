#!/usr/bin/python3
"""Float build against double build for scheme (a).

Usage: compare_float_double.py AUV_SIL_DOUBLE AUV_SIL_FLOAT SCENARIO OUTDIR

Runs both binaries on the scenario (120 s) and checks, with tolerances derived below:
  * both converge, convergence times within 1 s (the saturated start-up transient takes
    different bang-bang branches on rounding, so per-step agreement is only asked after it);
  * after t = 30 s every vehicle's position error agrees within 1e-3 m and every force within 5 N.
    Float resolves ~6e-8 relative (40 m -> 2.4e-6 m per operation) and its solver stops at a
    1e-4 relative step (2 m/s * 1e-4 * 0.1 s = 2e-5 m per step); the closed loop contracts these,
    measured agreement is 2e-5 m / 0.5 N, so 1e-3 m / 5 N leaves a margin of ~50 and 10.
Exit status 0 on agreement, 1 otherwise (prints the figures either way).
"""
import csv
import json
import os
import subprocess
import sys


def run(binary, scenario, out):
    subprocess.run([binary, "-s", scenario, "-o", out, "--duration", "120", "-q"], check=True)
    d = os.path.join(out, "hierarchical_dlmpc")
    with open(os.path.join(d, "summary.json")) as f:
        summary = json.load(f)
    with open(os.path.join(d, "run.csv")) as f:
        rows = list(csv.DictReader(f))
    return summary, rows


def main():
    dbl, flt, scenario, out = sys.argv[1:5]
    sd, rd = run(dbl, scenario, os.path.join(out, "double"))
    sf, rf = run(flt, scenario, os.path.join(out, "float"))
    ok = True
    td, tf = sd["convergence_time_s"], sf["convergence_time_s"]
    print(f"convergence time: double {td} s, float {tf} s")
    if td is None or tf is None or abs(td - tf) > 1.0:
        ok = False
    vehicles = sum(1 for k in rd[0] if k.startswith("epos_"))
    de = dt = 0.0
    for a, b in zip(rd, rf):
        if float(a["t"]) < 30.0:
            continue
        for i in range(1, vehicles + 1):
            for c in "xyz":
                de = max(de, abs(float(a[f"e{c}_{i}"]) - float(b[f"e{c}_{i}"])))
            for c in "XYZMN":
                dt = max(dt, abs(float(a[f"tau{c}_{i}"]) - float(b[f"tau{c}_{i}"])))
    print(f"t >= 30 s: max |e_double - e_float| = {de:.3g} m, max |tau_double - tau_float| = {dt:.3g} N")
    if de > 1e-3 or dt > 5.0:
        ok = False
    print("agree" if ok else "DISAGREE")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
