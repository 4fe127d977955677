#!/usr/bin/python3
"""The ASTASMC tuning sweep of docs/baselines.md.

    /usr/bin/python3 scripts/sweep_astasmc.py [--refine | --final] build/sim_host/auv_sil [scenario ...] > sweep.md

For every gain set of the grid below it appends an [astasmc] table to a copy of each scenario,
runs `auv_sil run --scheme astasmc`, and reads the two Table 3 metrics (convergence time, mean
AUV 3 error after 130 s) plus the smoothness (total variation of tau). Score per scenario:
conv / best_conv + err / best_err (each metric relative to the best in the grid, so both count
equally); the final score sums the scenarios. Lower is better. Prints a Markdown table.
"""
import itertools
import json
import os
import subprocess
import sys
import tempfile

GRID = {
    "lambda": [0.25, 0.5, 1.0],          # position DOFs; angles get 2x (faster, smaller errors)
    "omega1": [0.5, 1.0, 2.0, 4.0],      # adaptation speed (gamma1 = 2 so rate = omega1)
    "alpha_max": [1.0, 2.0, 4.0],        # position DOFs; angles get half
    "mu": [0.02, 0.05, 0.1],             # position DOFs; angles get 0.4x
    "epsilon": [0.5, 1.0],
}
# Second pass (--refine): around the first pass's best, whose lambda, mu and epsilon sat on
# the edge of GRID.
REFINE = {
    "lambda": [1.0, 1.5, 2.0],
    "omega1": [2.0, 4.0],
    "alpha_max": [1.0, 2.0],
    "mu": [0.01, 0.02],
    "epsilon": [0.25, 0.5],
}
# Third pass (--final): lambda and epsilon were again on the edge of REFINE.
FINAL = {
    "lambda": [2.0, 3.0],
    "omega1": [2.0, 4.0],
    "alpha_max": [2.0],
    "mu": [0.02],
    "epsilon": [0.125, 0.25],
}


def table(p):
    lp, am, mu = p["lambda"], p["alpha_max"], p["mu"]
    v = lambda a, b: f"[{a}, {a}, {a}, {b}, {b}]"
    return (
        "\n[astasmc]\n"
        f"lambda = {v(lp, 2 * lp)}\n"
        f"alpha_max = {v(am, am / 2)}\n"
        f"alpha_init = {v(min(0.5, am), min(0.2, am / 2))}\n"
        f"mu = {v(mu, 0.4 * mu)}\n"
        f"omega1 = {p['omega1']}\n"
        "gamma1 = 2.0\n"
        f"epsilon = {p['epsilon']}\n"
    )


def run(binary, scenario, p, tmp):
    with open(scenario) as f:
        text = f.read()
    path = os.path.join(tmp, "s.toml")
    with open(path, "w") as f:
        f.write(text + table(p))
    out = os.path.join(tmp, "out")
    subprocess.run([binary, "run", "-s", path, "--scheme", "astasmc", "-o", out, "-q"], check=True)
    with open(os.path.join(out, "astasmc", "summary.json")) as f:
        s = json.load(f)
    conv = s["convergence_time_s"]
    return (conv if conv is not None else float("inf"), s["tracked_mean_error_m"],
            s["total_variation_N"])


def main():
    args = [a for a in sys.argv[1:] if a not in ("--refine", "--final")]
    grid = REFINE if "--refine" in sys.argv else (FINAL if "--final" in sys.argv else GRID)
    binary = args[0]
    scenarios = args[1:] or ["sim_host/scenarios/paper.toml"]
    keys = list(grid)
    combos = [dict(zip(keys, vals)) for vals in itertools.product(*grid.values())]
    res = []
    with tempfile.TemporaryDirectory() as tmp:
        for p in combos:
            res.append((p, [run(binary, sc, p, tmp) for sc in scenarios]))
    score = []
    for j in range(len(scenarios)):
        best_c = min(r[1][j][0] for r in res)
        best_e = min(r[1][j][1] for r in res)
        for i, r in enumerate(res):
            s = r[1][j][0] / best_c + r[1][j][1] / best_e
            score.append((i, s)) if j == 0 else None
            if j > 0:
                score[i] = (i, score[i][1] + s)
    score.sort(key=lambda x: x[1])
    names = [os.path.splitext(os.path.basename(s))[0] for s in scenarios]
    head = "| rank | " + " | ".join(keys) + " | " + " | ".join(
        f"{n} conv (s) | {n} AUV3 err (m) | {n} TV (N)" for n in names) + " | score |"
    print(head)
    print("|" + "---|" * (2 + len(keys) + 3 * len(names)))
    for rank, (i, s) in enumerate(score, start=1):
        p, m = res[i]
        cells = " | ".join(f"{c:.1f} | {e:.4f} | {tv:.3g}" for c, e, tv in m)
        print(f"| {rank} | " + " | ".join(str(p[k]) for k in keys) + f" | {cells} | {s:.3f} |")


if __name__ == "__main__":
    main()
