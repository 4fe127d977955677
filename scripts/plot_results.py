#!/usr/bin/python3
"""Figures in the style of the paper's Figures 4-17 from an `auv_sil compare` results folder.

    /usr/bin/python3 scripts/plot_results.py results/paper [--quiet]

Reads <folder>/<scheme>/run.csv for every scheme that ran (schemes marked "not available in
this build" have no run.csv and are listed as such) and writes <folder>/figures/*.png:

  fig04_disturbance_estimation.png  ||tau_d - tau_d_hat|| per AUV, body-frame force error in
                                    N and N m (schemes with an observer; the earth-frame
                                    ||e_i3|| of docs/metrics.md is auv_observers' Figure 4)
  fig05_x.png ... fig09_psi.png     states x, y, z, theta, psi per AUV, one panel per scheme
  fig10_u.png ... fig14_r.png       velocities u, v, w, q, r (dashed: the velocity box)
  fig15_trajectories_3d.png         3-D trajectories and the reference slots
  fig16_tracking_errors.png         |p_i - p_ir| per AUV
  fig17_auv1_forces.png             AUV 1's forces X, Y, Z and moments M, N, schemes overlaid:
                                    the whole run and the first 30 s (the transient) enlarged

Exit status 3 if matplotlib/numpy cannot be imported (the caller prints the table anyway).
Uses Debian's python3-matplotlib and python3-numpy only.
"""
import json
import os
import sys

try:
    import numpy as np
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except Exception as exc:  # pragma: no cover - depends on the machine
    print(f"plot_results.py: cannot import numpy/matplotlib ({exc}); no figures", file=sys.stderr)
    sys.exit(3)

PAPER_ORDER = ["hierarchical_dlmpc", "conventional_dlmpc", "astasmc"]
LABEL = {
    "hierarchical_dlmpc": "(a) FFTESO + hierarchical DLMPC",
    "conventional_dlmpc": "(b) conventional DLMPC",
    "astasmc": "(c) ASTASMC",
}
# Figure 17's colours: red (a), green (b), blue (c).
COLOUR = {"hierarchical_dlmpc": "tab:red", "conventional_dlmpc": "tab:green", "astasmc": "tab:blue"}
AUV_COLOURS = ["tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown", "tab:pink",
               "tab:gray", "tab:olive", "tab:cyan", "tab:red"]
ETA = [("x", "x (m)"), ("y", "y (m)"), ("z", "z (m)"), ("theta", "theta (rad)"), ("psi", "psi (rad)")]
NU = [("u", "u (m/s)"), ("v", "v (m/s)"), ("w", "w (m/s)"), ("q", "q (rad/s)"), ("r", "r (rad/s)")]
TAU = [("X", "X (N)"), ("Y", "Y (N)"), ("Z", "Z (N)"), ("M", "M (N m)"), ("N", "N (N m)")]


def label(s):
    return LABEL.get(s, s)


def load_csv(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, i] for i, name in enumerate(header)}


def vehicles(run):
    n = 0
    while f"x_{n + 1}" in run:
        n += 1
    return n


def scenario_limits(folder):
    """Velocity and force boxes from the copied scenario.toml (tomllib: Python >= 3.11)."""
    try:
        import tomllib

        with open(os.path.join(folder, "scenario.toml"), "rb") as f:
            sc = tomllib.load(f)
        return sc["limits"]["velocity"], sc["limits"]["force"]
    except Exception:
        return None, None


def panels(n, title):
    fig, axes = plt.subplots(1, n, figsize=(5.0 * n, 3.6), squeeze=False, sharey=True)
    fig.suptitle(title)
    return fig, axes[0]


def save(fig, folder, name, written):
    fig.tight_layout()
    path = os.path.join(folder, "figures", name)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    written.append(path)


def main(argv):
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    folder = argv[1]
    quiet = "--quiet" in argv
    # The schemes of this run are the rows of table.csv (stale folders of earlier runs with
    # other --schemes are ignored); without a table, every sub-folder with a run.csv.
    table = os.path.join(folder, "table.csv")
    if os.path.exists(table):
        with open(table) as f:
            names = [line.split(",")[0] for line in f.read().splitlines()[1:] if line]
    else:
        names = [d for d in os.listdir(folder) if os.path.isdir(os.path.join(folder, d)) and d != "figures"]
        names.sort(key=lambda s: (PAPER_ORDER.index(s) if s in PAPER_ORDER else 100, s))
    runs, missing = {}, []
    for s in names:
        csv = os.path.join(folder, s, "run.csv")
        if os.path.exists(csv):
            runs[s] = load_csv(csv)
        else:
            reason = "not available in this build"
            try:
                with open(os.path.join(folder, s, "summary.json")) as f:
                    reason += ": " + json.load(f).get("reason", "")
            except Exception:
                pass
            missing.append((s, reason))
    os.makedirs(os.path.join(folder, "figures"), exist_ok=True)
    if not runs:
        print("plot_results.py: no run.csv in " + folder, file=sys.stderr)
        return 1
    schemes = list(runs)
    nu_max, tau_max = scenario_limits(folder)
    written = []

    # Figure 4: disturbance estimation error, only for schemes that estimate it.
    observed = [s for s in schemes
                if any(np.any(runs[s][f"taudhat{c}_1"] != 0) for c, _ in TAU)]
    if observed:
        fig, axes = panels(len(observed),
                           "Lumped-disturbance estimation error ||tau_d - tau_d_hat|| (body frame)")
        for ax, s in zip(axes, observed):
            r = runs[s]
            for i in range(vehicles(r)):
                err = np.sqrt(sum((r[f"taud{c}_{i+1}"] - r[f"taudhat{c}_{i+1}"]) ** 2 for c, _ in TAU))
                ax.semilogy(r["t"], np.maximum(err, 1e-6), color=AUV_COLOURS[i], label=f"AUV{i+1}")
            ax.set_title(label(s)); ax.set_xlabel("t (s)"); ax.grid(True, alpha=0.3)
        # Euclidean norm over the five body-frame components: N (X, Y, Z) and N m (M, N) mixed.
        axes[0].set_ylabel("||tau_d - tau_d_hat|| (N, N m)"); axes[0].legend(fontsize=8)
        save(fig, folder, "fig04_disturbance_estimation.png", written)

    # Figures 5-9: poses; 10-14: velocities.
    for fig_no, (key, ylabel) in enumerate(ETA, start=5):
        fig, axes = panels(len(schemes), f"State {key}_i")
        for ax, s in zip(axes, schemes):
            r = runs[s]
            for i in range(vehicles(r)):
                ax.plot(r["t"], r[f"{key}_{i+1}"], color=AUV_COLOURS[i], lw=1.2, label=f"AUV{i+1}")
                ax.plot(r["t"], r[f"{key}r_{i+1}"], color=AUV_COLOURS[i], lw=0.8, ls="--")
            ax.set_title(label(s)); ax.set_xlabel("t (s)"); ax.grid(True, alpha=0.3)
        axes[0].set_ylabel(ylabel); axes[0].legend(fontsize=8, title="dashed: reference")
        save(fig, folder, f"fig{fig_no:02d}_{key}.png", written)
    for k, (fig_no, (key, ylabel)) in enumerate(zip(range(10, 15), NU)):
        fig, axes = panels(len(schemes), f"State {key}_i")
        for ax, s in zip(axes, schemes):
            r = runs[s]
            for i in range(vehicles(r)):
                ax.plot(r["t"], r[f"{key}_{i+1}"], color=AUV_COLOURS[i], lw=1.0, label=f"AUV{i+1}")
            if nu_max:
                for sg in (1, -1):
                    ax.axhline(sg * nu_max[k], color="k", ls=":", lw=0.8)
            ax.set_title(label(s)); ax.set_xlabel("t (s)"); ax.grid(True, alpha=0.3)
        axes[0].set_ylabel(ylabel); axes[0].legend(fontsize=8)
        save(fig, folder, f"fig{fig_no:02d}_{key}.png", written)

    # Figure 15: 3-D trajectories.
    fig = plt.figure(figsize=(5.0 * len(schemes), 4.6))
    fig.suptitle("Three-dimensional trajectories (dashed: reference slots eta_r + d_ir)")
    for j, s in enumerate(schemes):
        ax = fig.add_subplot(1, len(schemes), j + 1, projection="3d")
        r = runs[s]
        for i in range(vehicles(r)):
            ax.plot(r[f"x_{i+1}"], r[f"y_{i+1}"], r[f"z_{i+1}"], color=AUV_COLOURS[i], lw=1.0, label=f"AUV{i+1}")
            ax.plot(r[f"xr_{i+1}"], r[f"yr_{i+1}"], r[f"zr_{i+1}"], color=AUV_COLOURS[i], lw=0.6, ls="--")
            ax.scatter([r[f"x_{i+1}"][0]], [r[f"y_{i+1}"][0]], [r[f"z_{i+1}"][0]], color=AUV_COLOURS[i], s=12)
        ax.set_title(label(s)); ax.set_xlabel("x (m)"); ax.set_ylabel("y (m)"); ax.set_zlabel("z (m)")
        if j == 0:
            ax.legend(fontsize=7)
    save(fig, folder, "fig15_trajectories_3d.png", written)

    # Figure 16: tracking errors.
    fig, axes = panels(len(schemes), "Tracking error |p_i - p_ir|")
    for ax, s in zip(axes, schemes):
        r = runs[s]
        for i in range(vehicles(r)):
            ax.semilogy(r["t"], np.maximum(r[f"epos_{i+1}"], 1e-5), color=AUV_COLOURS[i], lw=1.0, label=f"AUV{i+1}")
        ax.axhline(0.2, color="k", ls=":", lw=0.8)
        ax.set_title(label(s)); ax.set_xlabel("t (s)"); ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("|p_i - p_ir| (m)  (dotted: 0.2 m band)"); axes[0].legend(fontsize=8)
    save(fig, folder, "fig16_tracking_errors.png", written)

    # Figure 17: AUV 1's commanded forces and moments, schemes overlaid. Left the whole run,
    # right the first 30 s: the transient, where the schemes differ in smoothness, is a sliver
    # of the 300 s axis otherwise.
    zoom = 30.0
    fig, axes = plt.subplots(5, 2, figsize=(14, 11), sharex="col",
                             gridspec_kw={"width_ratios": [1.0, 1.3]})
    fig.suptitle(f"Control forces and moments of AUV 1 (right: the first {zoom:.0f} s)")
    for k, (key, ylabel) in enumerate(TAU):
        for col in range(2):
            ax = axes[k][col]
            for j, s in enumerate(schemes):
                t = runs[s]["t"]
                sel = t <= zoom if col == 1 else np.ones_like(t, dtype=bool)
                ax.plot(t[sel], runs[s][f"tau{key}_1"][sel], lw=0.9 if col == 0 else 1.1,
                        color=COLOUR.get(s, AUV_COLOURS[(j + 4) % len(AUV_COLOURS)]), label=label(s))
            if tau_max:
                for sg in (1, -1):
                    ax.axhline(sg * tau_max[k], color="k", ls=":", lw=0.8)
            ax.grid(True, alpha=0.3)
        axes[k][0].set_ylabel(ylabel)
        axes[k][1].set_xlim(0.0, zoom)
    axes[0][1].legend(fontsize=8)
    axes[-1][0].set_xlabel("t (s)"); axes[-1][1].set_xlabel("t (s), first 30 s")
    save(fig, folder, "fig17_auv1_forces.png", written)

    if not quiet:
        print(f"plot_results.py: {len(written)} figures in {os.path.join(folder, 'figures')}")
        for s, why in missing:
            print(f"plot_results.py: {s}: {why} (no panel)")
        if not observed:
            print("plot_results.py: Figure 4 skipped: no scheme in this folder estimates the disturbance")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
