#!/usr/bin/env python3
"""Plots `ins-eval sim --errors-csv` output: horizontal position error and heading error over
time, each against the ±σ the filter claimed, with dead-reckoning stretches shaded.

    python3 tests/eval/tools/plot_errors.py errors.csv out.png [title]

Needs matplotlib (`python3 -m pip install matplotlib`).
"""

import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

DEAD_RECKONING = 1 << 4


def main() -> int:
    if len(sys.argv) < 3:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    rows = list(csv.DictReader(open(sys.argv[1], newline="")))
    if not rows:
        print("no rows", file=sys.stderr)
        return 1
    t = [float(r["t_s"]) for r in rows]
    horizontal = [math.hypot(float(r["err_n_m"]), float(r["err_e_m"])) for r in rows]
    claimed = [float(r["claimed_horizontal_m"]) for r in rows]
    heading = [float(r["err_heading_deg"]) for r in rows]
    heading_sigma = [float(r["claimed_heading_deg"]) for r in rows]
    dead = [int(r["status"]) & DEAD_RECKONING != 0 for r in rows]

    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(11, 7))
    for ax in (ax1, ax2):
        start = None
        for ti, d in zip(t, dead):
            if d and start is None:
                start = ti
            if not d and start is not None:
                ax.axvspan(start, ti, color="0.9", lw=0)
                start = None
        if start is not None:
            ax.axvspan(start, t[-1], color="0.9", lw=0)
    ax1.plot(t, horizontal, lw=1, label="horizontal error")
    ax1.plot(t, claimed, lw=1, ls="--", label="claimed 1σ (horizontal)")
    ax1.set_yscale("log")
    ax1.set_ylabel("m")
    ax1.legend(loc="upper left")
    ax1.set_title(sys.argv[3] if len(sys.argv) > 3 else "position and heading error (grey: no GNSS)")
    ax2.plot(t, heading, lw=1, label="heading error")
    ax2.fill_between(t, [-2 * s for s in heading_sigma], [2 * s for s in heading_sigma],
                     alpha=0.25, label="claimed ±2σ")
    ax2.set_ylabel("degrees")
    ax2.set_xlabel("time, s")
    ax2.legend(loc="upper left")
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main())
