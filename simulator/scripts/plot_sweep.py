#!/usr/bin/python3
"""plot_sweep.py DIR: draws DIR/sweep.png from DIR/sweep.json (augur-sim sweep).

Left: the exclusive posterior right at 100 % against the sensor noise scale, per behavior and
for all of them, with 95 % confidence intervals over the seeds. Right: the percent executed from
which each behavior's mean L is highest (missing points: never highest).
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def errors(entries):
    """Means and (below, above) error bars; no bar where there is no interval."""
    means = [e["mean"] for e in entries]
    low = [e["mean"] - e["ci95"][0] if e["ci95"] else 0.0 for e in entries]
    high = [e["ci95"][1] - e["mean"] if e["ci95"] else 0.0 for e in entries]
    return means, [low, high]


def main(out):
    sweep = json.load(open(os.path.join(out, "sweep.json")))
    noise = sweep["noise"]
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4), dpi=110)
    for name, entry in sweep["behaviors"].items():
        means, bars = errors(entry["accuracy_100"])
        left.errorbar(noise, means, yerr=bars, label=name, capsize=3, linewidth=1.2, marker="o", markersize=3)
        right.plot(noise, [v if v is not None else float("nan") for v in entry["mean_curve_highest_from_percent"]],
                   label=name, marker="o", markersize=3, linewidth=1.2)
    means, bars = errors(sweep["accuracy_100"])
    left.errorbar(noise, means, yerr=bars, label="all", color="black", capsize=4, linewidth=2.4, marker="s")
    left.set_xlabel("sensor noise scale (1 = paper setting)")
    left.set_ylabel("right at 100 % (exclusive posterior)")
    left.set_ylim(0, 1.05)
    left.grid(alpha=0.3)
    left.legend(fontsize=7, loc="lower left")
    right.set_xlabel("sensor noise scale")
    right.set_ylabel("mean L highest from (percent executed)")
    right.set_ylim(0, 101)
    right.grid(alpha=0.3)
    seeds = ", ".join(str(s) for s in sweep["seeds"])
    fig.suptitle(f"{sweep['encoder']} encoder, {sweep['setting']} setting, seeds {seeds}, "
                 f"{sweep['episodes_per_behavior']} episodes per behavior and seed", fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "sweep.png"))
    plt.close(fig)


if __name__ == "__main__":
    main(sys.argv[1])
