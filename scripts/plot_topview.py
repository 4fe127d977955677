#!/usr/bin/python3
"""Top view of a fleet over its reference path, one panel per scheme, from an
`auv_sil compare` results folder:

    /usr/bin/python3 scripts/plot_topview.py RESULTS/<scenario> OUT.png

Solid: each AUV's true x-y track; dashed: its reference slot p_r + d_i (the path shifted by the
vehicle's offset); markers every 60 s. Uses Debian's python3-matplotlib and python3-numpy only.
"""
import os
import sys

try:
    import numpy as np
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except Exception as exc:  # pragma: no cover - depends on the machine
    print(f"plot_topview.py: cannot import numpy/matplotlib ({exc}); no figure", file=sys.stderr)
    sys.exit(3)

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from plot_results import AUV_COLOURS, PAPER_ORDER, label, load_csv, vehicles  # noqa: E402


def main(argv):
    if len(argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    folder, out = argv[1], argv[2]
    schemes = [s for s in PAPER_ORDER if os.path.exists(os.path.join(folder, s, "run.csv"))]
    if not schemes:
        print(f"plot_topview.py: no <scheme>/run.csv in {folder}", file=sys.stderr)
        return 2
    fig, axes = plt.subplots(1, len(schemes), figsize=(5 * len(schemes), 4.6), squeeze=False)
    for ax, s in zip(axes[0], schemes):
        r = load_csv(os.path.join(folder, s, "run.csv"))
        every = max(1, int(round(60.0 / (r["t"][1] - r["t"][0]))))
        for i in range(vehicles(r)):
            c = AUV_COLOURS[i % len(AUV_COLOURS)]
            ax.plot(r[f"xr_{i+1}"], r[f"yr_{i+1}"], color=c, lw=0.6, ls="--")
            # A vehicle that rejoins the fleet elsewhere ([[fleet_event]] pose) jumps: no line
            # across the jump (no vehicle moves 1 m in one control period).
            x = np.array(r[f"x_{i+1}"], dtype=float)
            y = np.array(r[f"y_{i+1}"], dtype=float)
            jump = np.hypot(np.diff(x), np.diff(y)) > 1.0
            x[1:][jump] = np.nan
            ax.plot(x, y, color=c, lw=1.0, label=f"AUV {i+1}")
            ax.plot(r[f"x_{i+1}"][::every], r[f"y_{i+1}"][::every], "o", color=c, ms=2.5)
        ax.set_title(label(s), fontsize=9)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, lw=0.3)
    axes[0][0].legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"plot_topview.py: wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
