#!/usr/bin/env python3
"""Histograms of the per-step times of bench_controller's loop benchmarks, side by side.

Usage:
  PNMPC_LOOP_CSV=build/seed.csv ./build/benchmarks/control/bench_controller \\
      --benchmark_filter='BM_SeedQuad/'
  PNMPC_LOOP_CSV=build/seed_condensed.csv ./build/benchmarks/control/bench_controller \\
      --benchmark_filter='BM_SeedQuadCondensed'
  /usr/bin/python3 scripts/plot_loops.py docs/figures/seed_steps.png \\
      "Riccati shortcut (default)=build/seed.csv" "condensed every step=build/seed_condensed.csv" \\
      --title "Seed configuration" --targets 15,30

Each CSV has one line per control step (step, step_us, kind: r a Riccati step with nothing
active, a a Riccati step that held a working set, f a fallback, q a step that solved the QP).
Each series is drawn as an outlined histogram (log y) with its median and p99 marked; a series
with Riccati steps also shows them filled. --targets draws vertical lines at the given times
(µs).
"""
import argparse
import csv

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def read(path):
    t, kind = [], []
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            t.append(float(row["step_us"]))
            kind.append(row["kind"])
    return np.array(t), np.array(kind)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("series", nargs="+", help="LABEL=CSV")
    ap.add_argument("--title", default="Time per control step")
    ap.add_argument("--targets", default="", help="comma-separated times in µs")
    args = ap.parse_args()

    data = []
    for s in args.series:
        label, _, path = s.partition("=")
        if not path:
            ap.error(f"series '{s}' is not LABEL=CSV")
        data.append((label, *read(path)))
    top = max(np.percentile(t, 99.9) for _, t, _ in data) * 1.3
    bins = np.linspace(0.0, top, 160)
    colors = ["tab:blue", "tab:orange", "tab:green", "tab:red"]

    fig, ax = plt.subplots(figsize=(10, 5))
    for i, (label, t, kind) in enumerate(data):
        c = colors[i % len(colors)]
        ric = t[(kind == "r") | (kind == "a")]
        if ric.size:
            held = np.count_nonzero(kind == "a")
            ax.hist(ric, bins=bins, color=c, alpha=0.35,
                    label=f"{label}: Riccati steps ({100.0 * ric.size / t.size:.1f} %, "
                    f"{100.0 * held / t.size:.1f} % with a working set)")
        p50, p99 = np.percentile(t, 50), np.percentile(t, 99)
        ax.hist(t, bins=bins, histtype="step", color=c, linewidth=1.5,
                label=f"{label}: all {t.size} steps, median {p50:.1f} µs, p99 {p99:.1f} µs")
        ax.axvline(p50, color=c, linestyle="--", linewidth=1)
        ax.axvline(p99, color=c, linestyle=":", linewidth=1)
    for v in [float(x) for x in args.targets.split(",") if x]:
        ax.axvline(v, color="tab:red", alpha=0.5, linewidth=2)
    if args.targets:
        ax.plot([], [], color="tab:red", alpha=0.5, linewidth=2, label=f"targets {args.targets} µs")
    ax.set_yscale("log")
    ax.set_xlim(0.0, top)
    ax.set_xlabel("prepare() + feedback() per step [µs] (dashed: median, dotted: p99)")
    ax.set_ylabel("steps")
    ax.set_title(args.title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)


if __name__ == "__main__":
    main()
