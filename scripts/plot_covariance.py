#!/usr/bin/env python3
"""Plot the Monte Carlo marker-covariance comparison written by test_covariance_monte_carlo.

Usage:
  PNMPC_COVARIANCE_CSV=build/covariance_mc.csv build/tests/vision/test_covariance_monte_carlo
  /usr/bin/python3 scripts/plot_covariance.py build/covariance_mc.csv docs/figures/covariance_mc.png
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def read_rows(path):
    with open(path, newline="") as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def cov_xz(row, prefix):
    return np.array([[row[prefix + "_xx"], row[prefix + "_xz"]],
                     [row[prefix + "_xz"], row[prefix + "_zz"]]])


def ellipse(c, n=200):
    w, v = np.linalg.eigh(c)
    t = np.linspace(0.0, 2.0 * np.pi, n)
    return v @ (np.sqrt(np.maximum(w, 0.0))[:, None] * np.vstack([np.cos(t), np.sin(t)]))


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    rows = read_rows(sys.argv[1])
    angles = sorted({r["angle_deg"] for r in rows})
    colors = dict(zip(angles, ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple"]))
    sigma = rows[0]["sigma_px"]
    draws = int(rows[0]["draws"])

    fig = plt.figure(figsize=(15, 8.5))
    grid = fig.add_gridspec(2, 4, height_ratios=[1.25, 1.0])
    ax = [fig.add_subplot(grid[0, 0:2]), fig.add_subplot(grid[0, 2:4])]
    for a in angles:
        sel = sorted((r for r in rows if r["angle_deg"] == a), key=lambda r: r["distance"])
        d = [r["distance"] for r in sel]
        c = colors[a]
        ax[0].plot(d, [r["ratio_marginal"] for r in sel], "-o", color=c,
                   label=f"full marginal, {a:.0f}°")
        ax[0].plot(d, [r["ratio_paper"] for r in sel], "--s", color=c, mfc="none",
                   label=f"paper (13), {a:.0f}°")
        ax[0].plot(d, [r["ratio_marginal_ippe_only"] for r in sel], ":", color=c, alpha=0.8,
                   label=f"full marginal vs IPPE w/o LM, {a:.0f}°")
        ax[1].plot(d, [r["frob_marginal"] for r in sel], "-o", color=c,
                   label=f"full marginal, {a:.0f}°")
        ax[1].plot(d, [r["frob_paper"] for r in sel], "--s", color=c, mfc="none",
                   label=f"paper (13), {a:.0f}°")
    ax[0].axhspan(0.75, 1.25, color="0.9", zorder=0, label="±25 %")
    ax[0].axhline(1.0, color="k", lw=0.8)
    ax[0].set_xlabel("distance [m]")
    ax[0].set_ylabel("trace(formula) / trace(empirical)")
    ax[0].set_title("Trace ratio of the predicted to the Monte Carlo covariance")
    ax[0].legend(fontsize=7, ncol=2)
    ax[1].set_xlabel("distance [m]")
    ax[1].set_ylabel("|Σ_formula − Σ_emp|_F / |Σ_emp|_F")
    ax[1].set_title("Relative Frobenius error")
    ax[1].set_ylim(bottom=0.0)
    ax[1].legend(fontsize=7, ncol=2)

    # 1-sigma ellipses in the camera (x, z) plane, whitened by the empirical covariance: the
    # Monte Carlo ellipse is the unit circle, a formula's ellipse shows its error by direction.
    picks = [(1.0, 30.0), (2.0, 0.0), (4.0, 0.0), (3.0, 60.0)]
    for k, (dist, a) in enumerate(picks):
        axe = fig.add_subplot(grid[1, k])
        r = next((r for r in rows if r["distance"] == dist and r["angle_deg"] == a), None)
        if r is None:
            continue
        ce = cov_xz(r, "emp")
        w, v = np.linalg.eigh(ce)
        W = v @ np.diag(1.0 / np.sqrt(w)) @ v.T
        for prefix, style, col, lab in (("emp", "-", "k", "Monte Carlo"),
                                        ("marg", "-", "tab:blue", "full marginal"),
                                        ("paper", "--", "tab:red", "paper (13)")):
            e = W @ ellipse(cov_xz(r, prefix))
            axe.plot(e[0], e[1], style, color=col, label=lab)
        axe.set_aspect("equal")
        axe.set_xlim(-1.4, 1.4)
        axe.set_ylim(-1.4, 1.4)
        sx, sz = 1e3 * np.sqrt(r["emp_xx"]), 1e3 * np.sqrt(r["emp_zz"])
        axe.set_title(f"{dist:.0f} m, {a:.0f}°  (MC σx {sx:.2f} mm, σz {sz:.1f} mm)", fontsize=9)
        axe.set_xlabel("whitened x–z plane")
        if k == 0:
            axe.legend(fontsize=7, loc="lower left")
    fig.suptitle(f"ArUco position covariance vs Monte Carlo PnP (IPPE_SQUARE + LM), "
                 f"σ = {sigma:g} px, {draws} draws per point, marker 0.2 m, f = 600 px")
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=110)


if __name__ == "__main__":
    main()
