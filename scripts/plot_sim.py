#!/usr/bin/env python3
"""Figures of a pnmpc-sim run from DIR/log.csv and DIR/summary.json.

usage: plot_sim.py DIR [--out FIGDIR]

Writes into FIGDIR (default DIR): path_xy.png (Figs. 3, 6), cbeta.png (Fig. 4),
marker_tracking.png (Fig. 5), thrusts_inputs.png (Figs. 9-10), solve_time_hist.png (Fig. 7).
"""
import argparse
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def load(run_dir):
    with open(os.path.join(run_dir, "log.csv"), newline="") as f:
        rows = list(csv.reader(f))
    head, body = rows[0], rows[1:]
    cols = {}
    for k, name in enumerate(head):
        vals = [r[k] for r in body]
        try:
            cols[name] = np.array([float(v) for v in vals])
        except ValueError:
            cols[name] = np.array(vals)
    summary = {}
    sp = os.path.join(run_dir, "summary.json")
    if os.path.exists(sp):
        with open(sp) as f:
            summary = json.load(f)
    return cols, summary


def count(cols, prefix, suffix):
    n = 0
    while f"{prefix}{n}{suffix}" in cols:
        n += 1
    return n


def rotation(qw, qx, qy, qz):
    return np.array([
        [1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qw * qz), 2 * (qx * qz + qw * qy)],
        [2 * (qx * qy + qw * qz), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qw * qx)],
        [2 * (qx * qz - qw * qy), 2 * (qy * qz + qw * qx), 1 - 2 * (qx * qx + qy * qy)]])


def title(summary, what):
    name = summary.get("scenario", "")
    ctrl = summary.get("controller", "")
    return f"{name} ({ctrl}): {what}" if name else what


def path_xy(c, s, out):
    t = c["t"]
    fig, ax = plt.subplots(figsize=(7, 6))
    ax.plot(c["ref_x"], c["ref_y"], "k--", lw=1, label="reference")
    ax.plot(c["x"], c["y"], "k-", lw=1.2, label="vehicle")
    every = max(1, int(round(0.3 / max(t[1] - t[0], 1e-9)))) if len(t) > 1 else 1
    idx = np.arange(0, len(t), every)
    sc = ax.scatter(c["x"][idx], c["y"][idx], c=c["z"][idx] - c["ref_z"][idx], cmap="viridis",
                    s=14, zorder=3)
    fig.colorbar(sc, ax=ax, label="z - z_ref [m]")
    # body x axis (the front camera's principal axis in the paper's setup), every 0.3 s
    for k in idx:
        R = rotation(c["qw"][k], c["qx"][k], c["qy"][k], c["qz"][k])
        d = R[:, 0]
        ax.plot([c["x"][k], c["x"][k] + 0.35 * d[0]], [c["y"][k], c["y"][k] + 0.35 * d[1]],
                color="tab:blue", lw=0.6)
    npairs = count(c, "p", "_marker_x")
    for j in range(npairs):
        mx, my = c[f"p{j}_marker_x"], c[f"p{j}_marker_y"]
        if np.ptp(mx) + np.ptp(my) > 1e-6:
            ax.plot(mx, my, ":", color="tab:red", lw=1)
        ax.plot(mx[0], my[0], "ko", ms=7)
        ax.annotate(f"marker {j}", (mx[0], my[0]), textcoords="offset points", xytext=(5, 5))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(loc="best")
    ax.set_title(title(s, "(x, y) path, body x axis every 0.3 s"))
    fig.tight_layout()
    fig.savefig(os.path.join(out, "path_xy.png"), dpi=130)
    plt.close(fig)


def cbeta(c, s, out):
    npairs = count(c, "p", "_c_beta")
    fig, axs = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for j in range(npairs):
        line, = axs[0].plot(c["t"], c[f"p{j}_c_beta"], lw=1, label=f"pair {j}: c_beta")
        axs[0].plot(c["t"], c[f"p{j}_c_beta_min"], "--", color=line.get_color(), lw=1,
                    label=f"pair {j}: bound (image corner)")
        v = np.where(np.isfinite(c[f"p{j}_fov_violation"]), c[f"p{j}_fov_violation"], np.nan)
        axs[1].plot(c["t"], v, lw=1, color=line.get_color(), label=f"pair {j}")
    axs[1].axhline(0.0, color="k", lw=0.8)
    axs[0].set_ylabel("cos beta")
    axs[1].set_ylabel("max(|x/z|-tan a_h, |y/z|-tan a_v)")
    axs[1].set_xlabel("t [s]")
    axs[0].legend(fontsize=7, loc="lower left")
    axs[1].legend(fontsize=7)
    for a in axs:
        a.grid(alpha=0.3)
    axs[0].set_title(title(s, "perception constraints (<= 0 below: visible)"))
    fig.tight_layout()
    fig.savefig(os.path.join(out, "cbeta.png"), dpi=130)
    plt.close(fig)


def marker_tracking(c, s, out):
    npairs = count(c, "p", "_marker_x")
    # the pair whose marker moves most (the followed one in scenario 2), else pair 0
    best, j = -1.0, 0
    for k in range(npairs):
        m = np.ptp(c[f"p{k}_marker_x"]) + np.ptp(c[f"p{k}_marker_y"])
        if m > best:
            best, j = m, k
    fig, axs = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for a, ax_name in zip(axs, ["x", "y"]):
        a.plot(c["t"], c[ax_name], "b-", lw=1.2, label=f"vehicle {ax_name}")
        est = np.where(c[f"p{j}_active"] > 0.5, c[f"p{j}_marker_est_{ax_name}"], np.nan)
        a.plot(c["t"], est, "r--", lw=1, label=f"marker {j} {ax_name}, estimated")
        a.plot(c["t"], c[f"p{j}_marker_{ax_name}"], "k:", lw=1.2, label=f"marker {j} {ax_name}, true")
        a.set_ylabel(f"{ax_name} [m]")
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    axs[1].set_xlabel("t [s]")
    axs[0].set_title(title(s, "position vs measured and true marker"))
    fig.tight_layout()
    fig.savefig(os.path.join(out, "marker_tracking.png"), dpi=130)
    plt.close(fig)


def thrusts(c, s, out):
    n = count(c, "gamma", "")
    lim = s.get("limits", {})
    fig, axs = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    for i in range(n):
        line, = axs[0].plot(c["t"], c[f"gamma{i}"], lw=1, label=f"rotor {i}")
        axs[1].plot(c["t"], c[f"u{i}"], lw=0.8, color=line.get_color())
    if lim:
        axs[0].axhline(min(lim["gamma_min"]), color="k", ls="--", lw=1, label="bounds")
        axs[0].axhline(max(lim["gamma_max"]), color="k", ls="--", lw=1)
    axs[1].plot(c["t"], np.min([c[f"u_lo{i}"] for i in range(n)], axis=0), "k--", lw=1,
                label="rate bounds")
    axs[1].plot(c["t"], np.max([c[f"u_hi{i}"] for i in range(n)], axis=0), "k--", lw=1)
    axs[0].set_ylabel("thrust gamma [N]")
    axs[1].set_ylabel("input u = gamma_dot [N/s]")
    axs[1].set_xlabel("t [s]")
    axs[0].legend(fontsize=7, ncol=4)
    axs[1].legend(fontsize=7)
    for a in axs:
        a.grid(alpha=0.3)
    axs[0].set_title(title(s, "thrusts and inputs vs their bounds"))
    fig.tight_layout()
    fig.savefig(os.path.join(out, "thrusts_inputs.png"), dpi=130)
    plt.close(fig)


def solve_hist(c, s, out):
    t_ms = c["solve_us"] / 1000.0
    fig, ax = plt.subplots(figsize=(7, 4))
    hi = np.percentile(t_ms, 99.9) if len(t_ms) else 1.0
    bins = np.linspace(0.0, max(hi, 1e-3), 60)
    w = np.full(len(t_ms), 100.0 / max(len(t_ms), 1))
    clipped = np.clip(t_ms, 0, bins[-1])
    kinds = c.get("step_kind")
    if kinds is not None and kinds.dtype.kind in "US" and not np.all(kinds == "none"):
        # Stacked by the NMPC's kind of step (core/status.hpp, StepKind).
        names = [k for k in ("riccati", "held", "fallback", "qp") if np.any(kinds == k)]
        colors = {"riccati": "tab:green", "held": "tab:blue", "fallback": "tab:red",
                  "qp": "tab:orange"}
        ax.hist([clipped[kinds == k] for k in names], bins=bins,
                weights=[w[kinds == k] for k in names], stacked=True, color=[colors[k] for k in names],
                label=[f"{k} ({100.0 * np.mean(kinds == k):.1f} %)" for k in names])
    else:
        ax.hist(clipped, bins=bins, weights=w, color="tab:blue")
    p = s.get("solve_time_us", {})
    if p:
        for key, ls in (("p95", "--"), ("p99", ":")):
            ax.axvline(p[key] / 1000.0, color="k", ls=ls, lw=1, label=f"{key} {p[key]/1000:.3f} ms")
        ax.legend()
    ax.set_xlabel("computation time per control step [ms] (last bin: >= p99.9)")
    ax.set_ylabel("% of steps")
    ax.grid(alpha=0.3)
    ax.set_title(title(s, f"computation time, {len(t_ms)} steps, max {t_ms.max():.2f} ms"))
    fig.tight_layout()
    fig.savefig(os.path.join(out, "solve_time_hist.png"), dpi=130)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("dir")
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    out = a.out or a.dir
    os.makedirs(out, exist_ok=True)
    c, s = load(a.dir)
    if len(c.get("t", [])) < 2:
        sys.exit(f"plot_sim.py: {a.dir}/log.csv has fewer than two rows")
    for f in (path_xy, cbeta, marker_tracking, thrusts, solve_hist):
        f(c, s, out)
    print(f"plot_sim.py: figures in {out}")


if __name__ == "__main__":
    main()
