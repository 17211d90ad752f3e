#!/usr/bin/python3
"""plot_render.py: draws an `augur-sim render` scene: a PNG of one moment, or an animated GIF.

Usage: /usr/bin/python3 plot_render.py SCENE.json OUT.png|OUT.gif
Top-down view like the paper's figures 1 and 2: walls and furniture, the observer and its laser
scan, the agent, its track with the 3-sigma covariance ellipse and its trail, the planned lap;
beside it the live non-exclusive likelihood L of every model.
"""
import json
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib import animation  # noqa: E402
from matplotlib.patches import Circle, Ellipse  # noqa: E402


def ellipse(track, sigmas=3.0):
    xx, xy, yy = track["cov"]
    half_trace, det = (xx + yy) / 2, xx * yy - xy * xy
    root = math.sqrt(max(half_trace * half_trace - det, 0.0))
    big, small = half_trace + root, max(half_trace - root, 0.0)
    angle = math.degrees(0.5 * math.atan2(2 * xy, xx - yy))
    return Ellipse((track["x"], track["y"]), 2 * sigmas * math.sqrt(big), 2 * sigmas * math.sqrt(small),
                   angle=angle, fill=False, color="tab:red", linewidth=1.2)


def draw(scene, frame, ax, bars):
    ax.clear()
    for x0, y0, x1, y1 in scene["segments"]:
        ax.plot([x0, x1], [y0, y1], color="black", linewidth=1.5)
    for x, y, r in scene["circles"]:
        ax.add_patch(Circle((x, y), r, color="dimgray"))
    px, py = zip(*scene["path"])
    ax.plot(px, py, color="tab:green", linestyle="--", linewidth=0.8, label="lap")
    ox, oy, oth = scene["observer"]
    if frame["scan"]:
        sx, sy = zip(*frame["scan"])
        for x, y in frame["scan"][::3]:  # the beams, faintly
            ax.plot([ox, x], [oy, y], color="tab:orange", alpha=0.12, linewidth=0.5)
        ax.scatter(sx, sy, s=2.0, color="tab:orange", label="laser")
    ax.add_patch(Circle((ox, oy), scene["radius"], color="tab:blue"))
    ax.plot([ox, ox + 0.35 * math.cos(oth)], [oy, oy + 0.35 * math.sin(oth)], color="white", linewidth=1.5)
    ax_, ay_, ath = frame["agent"]
    ax.add_patch(Circle((ax_, ay_), scene["radius"], color="tab:purple", alpha=0.8))
    ax.plot([ax_, ax_ + 0.3 * math.cos(ath)], [ay_, ay_ + 0.3 * math.sin(ath)], color="white", linewidth=1.2)
    if frame["trail"]:
        tx, ty = zip(*frame["trail"])
        ax.plot(tx, ty, color="tab:red", linewidth=1.0, label="track")
    if "track" in frame:
        ax.add_patch(ellipse(frame["track"]))
    # Zoom on the observer and the lap, as the paper's figures do.
    xs = [ox] + list(px)
    ys = [oy] + list(py)
    margin = 1.5
    ax.set_xlim(min(xs) - margin, max(xs) + margin)
    ax.set_ylim(min(ys) - margin, max(ys) + margin)
    ax.set_aspect("equal")
    ax.set_title(f"{scene['world']}: {scene['behavior']}, {frame['percent']:.0f} % done, t = {frame['t']:.1f} s",
                 fontsize=9)
    ax.legend(fontsize=7, loc="lower left")
    bars.clear()
    models = scene["models"]
    values = [frame["likelihood"][m] for m in models]
    colors = ["tab:purple" if m == scene["behavior"] else "tab:gray" for m in models]
    bars.barh(models, values, color=colors)
    bars.set_xlim(0, 1)
    bars.set_title(f"L after {frame['events']} events", fontsize=9)
    bars.tick_params(labelsize=7)


def main(scene_file, out):
    scene = json.load(open(scene_file))
    fig, (ax, bars) = plt.subplots(1, 2, figsize=(8.5, 4.6), dpi=70, gridspec_kw={"width_ratios": [3, 1.2]})
    frames = scene["frames"]
    if out.endswith(".gif"):
        anim = animation.FuncAnimation(fig, lambda i: draw(scene, frames[i], ax, bars), frames=len(frames))
        anim.save(out, writer=animation.PillowWriter(fps=8))
    else:
        draw(scene, frames[0], ax, bars)
        fig.tight_layout()
        fig.savefig(out)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
