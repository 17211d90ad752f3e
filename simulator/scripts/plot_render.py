#!/usr/bin/python3
"""plot_render.py: draws an `augur-sim render` scene: a PNG of one moment, or an animated GIF.

Usage: /usr/bin/python3 plot_render.py SCENE.json OUT.png|OUT.gif
Top-down view like the paper's figures 1 and 2: the whole world (walls and furniture), the
observer and its laser scan, the agent, its track's trail and the planned lap; an inset zooms on
the tracked agent (beside the world), where the track's 3-sigma covariance ellipse (a few centimetres, drawn 10
times larger) and the laser returns on the agent show; beside it the live non-exclusive
likelihood L of every model.
"""
import json
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib import animation  # noqa: E402
from matplotlib.patches import Circle, Ellipse  # noqa: E402


ELLIPSE_MAGNIFICATION = 10.0  # the 3-sigma ellipse is centimetres across: drawn 10 times larger
ZOOM_HALF_WIDTH = 0.6         # m around the track in the inset


def ellipse(track, sigmas=3.0, magnification=1.0):
    xx, xy, yy = track["cov"]
    half_trace, det = (xx + yy) / 2, xx * yy - xy * xy
    root = math.sqrt(max(half_trace * half_trace - det, 0.0))
    big, small = half_trace + root, max(half_trace - root, 0.0)
    angle = math.degrees(0.5 * math.atan2(2 * xy, xx - yy))
    scale = 2 * sigmas * magnification
    return Ellipse((track["x"], track["y"]), scale * math.sqrt(big), scale * math.sqrt(small),
                   angle=angle, fill=False, color="tab:red", linewidth=1.2,
                   label=f"3σ covariance ×{magnification:.0f}")


def draw_world(scene, ax):
    for x0, y0, x1, y1 in scene["segments"]:
        ax.plot([x0, x1], [y0, y1], color="black", linewidth=1.2)
    for x, y, r in scene["circles"]:
        ax.add_patch(Circle((x, y), r, color="dimgray"))


def draw_zoom(scene, frame, zoom):
    """The inset: the tracked agent, the laser returns on it, the trail and the covariance."""
    zoom.clear()
    zoom.set_xticks([])
    zoom.set_yticks([])
    if "track" not in frame:
        zoom.set_visible(False)
        return
    zoom.set_visible(True)
    track = frame["track"]
    ax_, ay_, _ = frame["agent"]
    zoom.add_patch(Circle((ax_, ay_), scene["radius"], color="tab:purple", alpha=0.35))
    if frame["scan"]:
        sx, sy = zip(*frame["scan"])
        zoom.scatter(sx, sy, s=6.0, color="tab:orange")
    if frame["trail"]:
        tx, ty = zip(*frame["trail"])
        zoom.plot(tx, ty, color="tab:red", linewidth=1.0)
    zoom.add_patch(ellipse(track, magnification=ELLIPSE_MAGNIFICATION))
    zoom.plot([track["x"]], [track["y"]], marker="+", color="tab:red")
    zoom.set_xlim(track["x"] - ZOOM_HALF_WIDTH, track["x"] + ZOOM_HALF_WIDTH)
    zoom.set_ylim(track["y"] - ZOOM_HALF_WIDTH, track["y"] + ZOOM_HALF_WIDTH)
    zoom.set_aspect("equal")
    zoom.legend(fontsize=6, loc="lower left")
    zoom.set_title(f"the track, ±{ZOOM_HALF_WIDTH} m around it", fontsize=7)


def draw(scene, frame, ax, zoom, bars):
    ax.clear()
    draw_world(scene, ax)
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
    # The whole world, as the paper's figures show the room.
    xs = [v for x0, _, x1, _ in scene["segments"] for v in (x0, x1)] + [ox] + list(px)
    ys = [v for _, y0, _, y1 in scene["segments"] for v in (y0, y1)] + [oy] + list(py)
    margin = 0.5
    ax.set_xlim(min(xs) - margin, max(xs) + margin)
    ax.set_ylim(min(ys) - margin, max(ys) + margin)
    ax.set_aspect("equal")
    draw_zoom(scene, frame, zoom)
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
    fig = plt.figure(figsize=(9.5, 5.6), dpi=70)
    grid = fig.add_gridspec(2, 2, width_ratios=[3, 1.2])
    ax = fig.add_subplot(grid[:, 0])
    zoom = fig.add_subplot(grid[0, 1])
    bars = fig.add_subplot(grid[1, 1])
    frames = scene["frames"]
    if out.endswith(".gif"):
        draw(scene, frames[0], ax, zoom, bars)
        fig.tight_layout()
        anim = animation.FuncAnimation(fig, lambda i: draw(scene, frames[i], ax, zoom, bars), frames=len(frames))
        anim.save(out, writer=animation.PillowWriter(fps=8))
    else:
        draw(scene, frames[0], ax, zoom, bars)
        fig.tight_layout()
        fig.savefig(out)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
