#!/usr/bin/python3
"""plot_continuous.py: draws the timelines of an `augur-sim experiment --setting continuous` directory.

Usage: /usr/bin/python3 plot_continuous.py DIR
Reads DIR/truth.jsonl and DIR/detections.jsonl; writes DIR/timeline-agent-<k>.png, one per
simulated agent: its true behavior instances above (each under the track id that followed it),
the detections of those track ids below (the final interval of each instance; confirmed ones
solid, never-confirmed ones faint), coloured by behavior. "none" is left blank.
"""
import collections
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

BEHAVIORS = ["concave_box", "convex_box", "hourglass", "rectangle", "trapezoid", "triangle"]


def read_lines(path):
    if not os.path.exists(path):
        return []
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def colour_of(behavior):
    palette = plt.get_cmap("tab10")
    if behavior in BEHAVIORS:
        return palette(BEHAVIORS.index(behavior))
    return palette(9)


def final_instances(detections):
    """The last sample of each (agent, behavior, hypothesis), and whether it was ever confirmed."""
    last, confirmed = {}, set()
    for d in detections:
        key = (d["agent_id"], d["behavior"], d.get("hypothesis", 0))
        last[key] = d
        if d["state"] == "confirmed":
            confirmed.add(key)
    return [(d, key in confirmed) for key, d in last.items()]


def main(out):
    truth = read_lines(os.path.join(out, "truth.jsonl"))
    detections = read_lines(os.path.join(out, "detections.jsonl"))
    instances = final_instances(detections)
    by_agent = collections.defaultdict(list)
    for t in truth:
        by_agent[t["agent"]].append(t)
    end = max([t["end"] for t in truth] + [0.0])
    for agent, segments in sorted(by_agent.items()):
        tracks = {t["agent_id"] for t in segments if t["agent_id"] != 0}
        fig, ax = plt.subplots(figsize=(12, 2.4), dpi=110)
        for t in segments:
            if t["behavior"] == "none":
                continue
            ax.broken_barh([(t["start"], t["end"] - t["start"])], (1.1, 0.8), color=colour_of(t["behavior"]))
        for d, was_confirmed in instances:
            if d["agent_id"] not in tracks:
                continue
            ax.broken_barh([(d["start"], max(d["end"] - d["start"], 0.1))], (0.1, 0.8),
                           color=colour_of(d["behavior"]), alpha=1.0 if was_confirmed else 0.3)
        for t in segments:  # segment boundaries (behavior or track id changes), as thin lines
            if t["start"] > 0:
                ax.axvline(t["start"], color="0.85", linewidth=0.5, zorder=0)
        ax.set_xlim(0, end)
        ax.set_ylim(0, 2)
        ax.set_yticks([0.5, 1.5])
        ax.set_yticklabels(["detected", "truth"])
        ax.set_xlabel("simulated time (s)")
        ids = ", ".join(str(i) for i in sorted(tracks)) or "none"
        ax.set_title(f"agent {agent} (track ids {ids})", fontsize=10)
        ax.legend(handles=[Patch(color=colour_of(b), label=b) for b in BEHAVIORS], loc="upper center",
                  bbox_to_anchor=(0.5, -0.35), ncol=6, fontsize=8, frameon=False)
        fig.tight_layout()
        fig.savefig(os.path.join(out, f"timeline-agent-{agent}.png"))
        plt.close(fig)


if __name__ == "__main__":
    main(sys.argv[1])
