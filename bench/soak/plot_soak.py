#!/usr/bin/python3
# plot_soak.py: augurd's RSS and the estimates lost over a soak run, from soak_bench's CSV.
# Usage: /usr/bin/python3 bench/soak/plot_soak.py soak.csv soak.png   (Debian's python3-matplotlib)
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(csv_path, png_path):
    with open(csv_path) as f:
        rows = list(csv.DictReader(f))
    t = [float(r["time_s"]) for r in rows]
    rss_mib = [int(r["rss_kib"]) / 1024 for r in rows]
    behind = [int(r["estimates_expected"]) - int(r["estimates_received"]) for r in rows]
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(8, 5))
    top.plot(t, rss_mib)
    top.set_ylabel("augurd RSS (MiB)")
    top.set_ylim(bottom=0)
    top.grid(True)
    bottom.plot(t, behind)
    bottom.set_ylabel("estimates in flight")
    bottom.set_xlabel("time (s)")
    bottom.grid(True)
    fig.suptitle("augurd soak: " + csv_path)
    fig.tight_layout()
    fig.savefig(png_path, dpi=100)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
