#!/usr/bin/python3
"""plot_experiment.py: draws an `augur-sim experiment` directory's figures with matplotlib.

Usage: /usr/bin/python3 plot_experiment.py DIR
Reads DIR/curves.json and DIR/summary.json; writes DIR/<behavior>.png (mean L of each model with
non-zero L against percent executed, like the paper's figures 4-9) and DIR/confusion.png.
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(out):
    curves = json.load(open(os.path.join(out, "curves.json")))
    summary = json.load(open(os.path.join(out, "summary.json")))
    models = curves["models"]
    percent = list(range(101))
    for behavior, data in curves["behaviors"].items():
        mean = data["mean_curve"]
        fig, ax = plt.subplots(figsize=(6, 3.6), dpi=110)
        for k, model in enumerate(models):
            values = [row[k] for row in mean]
            if max(values) <= 0.0:
                continue  # the paper plots only models with non-zero L
            ax.plot(percent, values, label=model, linewidth=2.2 if model == behavior else 1.2)
        b = summary["behaviors"][behavior]
        if b.get("oracle_percent") is not None:
            ax.axvline(b["oracle_percent"], color="grey", linestyle=":", linewidth=1, label="oracle")
        ax.set_xlim(0, 100)
        ax.set_ylim(0, 1.05)
        ax.set_xlabel("percent of the behavior executed")
        ax.set_ylabel("mean L (non-exclusive)")
        ax.set_title(f"{behavior}: {summary['encoder']} encoder, {summary['setting']} setting")
        ax.legend(fontsize=7, loc="upper left")
        ax.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(os.path.join(out, f"{behavior}.png"))
        plt.close(fig)

    labels = curves["confusion"]["labels"]
    counts = curves["confusion"]["counts"]
    fig, ax = plt.subplots(figsize=(5.4, 4.6), dpi=110)
    columns = labels + ["none"]
    ax.imshow(counts, cmap="Blues")
    ax.set_xticks(range(len(columns)), columns, rotation=45, ha="right", fontsize=8)
    ax.set_yticks(range(len(labels)), labels, fontsize=8)
    for i, row in enumerate(counts):
        for j, value in enumerate(row):
            if value:
                ax.text(j, i, str(value), ha="center", va="center", fontsize=8)
    ax.set_xlabel("most likely at 100 % (exclusive posterior)")
    ax.set_ylabel("true behavior")
    ax.set_title(f"{summary['encoder']}, {summary['setting']} setting")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "confusion.png"))
    plt.close(fig)


if __name__ == "__main__":
    main(sys.argv[1])
