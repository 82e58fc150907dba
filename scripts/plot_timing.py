#!/usr/bin/env python3
"""Histogram of the per-step times written by BM_WorstStep_2_20 (issue 8, "Bounded time").

Usage:
  PNMPC_WORST_CSV=build/worst.csv ./build/benchmarks/control/bench_controller \\
      --benchmark_filter=WorstStep
  /usr/bin/python3 scripts/plot_timing.py build/worst.csv docs/figures/worst_step.png

The CSV has one line per control step (step, wall_us, cpu_us, qp_iterations, status); the
histogram is of the thread CPU time (log y), with the wall time drawn as an outline, and the
median, p99, p99.9 and max of the CPU time marked.
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def read_times(path):
    wall, cpu = [], []
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            wall.append(float(row["wall_us"]))
            cpu.append(float(row["cpu_us"]))
    return np.array(wall), np.array(cpu)


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    wall, cpu = read_times(sys.argv[1])
    top = max(1000.0, wall.max(), cpu.max()) * 1.05
    bins = np.linspace(0.0, top, 200)

    fig, ax = plt.subplots(figsize=(10, 5))
    ax.hist(cpu, bins=bins, color="tab:blue", alpha=0.8, label="thread CPU time")
    ax.hist(wall, bins=bins, histtype="step", color="tab:gray", label="wall time")
    ax.set_yscale("log")
    marks = [("median", np.median(cpu), "tab:green"),
             ("p99", np.percentile(cpu, 99), "tab:orange"),
             ("p99.9", np.percentile(cpu, 99.9), "tab:red"),
             ("max", cpu.max(), "black")]
    for name, value, color in marks:
        ax.axvline(value, color=color, ls="--", lw=1.2, label=f"CPU {name} {value:.0f} µs")
    ax.axvline(1000.0, color="tab:red", lw=2.0, alpha=0.4, label="1 ms target")
    over = int((cpu > 1000.0).sum())
    ax.set_xlabel("prepare() + feedback() per step [µs]")
    ax.set_ylabel("steps")
    ax.set_title(f"Quad, 2 pairs, N = 20, 500 Hz: {len(cpu):,} steps "
                 f"({len(cpu) * 0.002 / 60:.0f} min of flight), {over} CPU steps over 1 ms")
    ax.legend(loc="upper right", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=120)


if __name__ == "__main__":
    main()
