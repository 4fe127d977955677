#!/usr/bin/python3
"""Figure 4 style plot of ||e_i3(t)|| per AUV and observer.

Usage: /usr/bin/python3 scripts/plot_observers.py observer_errors.csv out.png
The CSV comes from auv_observers (columns t, <kind>_auv<i>).
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

LABELS = {
    "fftes": "FFTESO (8)",
    "ftes_homogeneous": "conventional FTESO (stand-in [19])",
    "ftes_third_order": "third-order FTESO (stand-in [31])",
    "leso": "linear ESO",
}


def main(csv_path, png_path):
    data = np.genfromtxt(csv_path, delimiter=",", names=True)
    names = data.dtype.names
    t = data["t"]
    kinds, auvs = [], []
    for n in names[1:]:
        kind, auv = n.rsplit("_auv", 1)
        if kind not in kinds:
            kinds.append(kind)
        if int(auv) not in auvs:
            auvs.append(int(auv))
    fig, axes = plt.subplots(len(auvs), 1, figsize=(8, 2.2 * len(auvs)), sharex=True)
    axes = np.atleast_1d(axes)
    for ax, auv in zip(axes, auvs):
        for kind in kinds:
            ax.plot(t, data["%s_auv%d" % (kind, auv)], lw=1.0, label=LABELS.get(kind, kind))
        ax.set_ylabel(r"$\|e_{%d3}\|$" % auv)
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("t (s)")
    fig.suptitle("Lumped-disturbance estimation error per AUV (cf. paper Fig. 4)", fontsize=10)
    fig.tight_layout()
    fig.savefig(png_path, dpi=100)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
