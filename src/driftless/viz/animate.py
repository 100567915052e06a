"""3D animation of an executed plan from the full-order simulation (GIF; MP4 when ffmpeg exists).

Stick figure of the biped (tibias, femurs, pelvis, torso) in world coordinates, obstacles drawn on
the ground, a camera that follows the CoM, and the frame counter and the stride's primitive in the
title.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import DriftlessError, GaitFailure

CHAIN = ("stance_toe", "stance_knee", "stance_hip", "swing_hip", "swing_knee", "swing_toe")


@dataclass(frozen=True)
class Animation:
    gif: Path
    mp4: Path | None
    frames: int
    strides: int


def walk_frames(pipe, plan, samples_per_phase: int = 5, max_strides: int | None = None):
    """Simulate the plan on the full-order model and return per-frame skeletons and labels."""
    from ..experiments.execute import replay_full
    names = pipe.library.names
    n_strides = len(plan.primitives[:max_strides])
    if n_strides == 0:
        raise DriftlessError("the plan has no strides to animate")
    skeletons, torso, labels, com = [], [], [], []
    done = 0
    try:
        for k, p, o in replay_full(pipe, plan, samples_per_phase, max_strides):
            for frame, rec in o.records:
                for q in rec.q:
                    pos = pipe.model.body_positions(q)
                    skeletons.append(np.array([frame.point(pos[n]) for n in CHAIN]))
                    torso.append(np.array([frame.point(pos["pelvis"]), frame.point(pos["torso_top"])]))
                    com.append(frame.point(pipe.model.com(q)))
                    labels.append(f"stride {k + 1}/{n_strides}: {names[p]}")
            done += 1
    except GaitFailure as exc:
        if done == 0:
            raise DriftlessError(f"the robot falls in the first stride of the plan ({exc}); nothing to animate") from None
    return np.array(skeletons), np.array(torso), labels, np.array(com), done


def animate(pipe, plan, env, out: str | Path, fps: int = 20, max_frames: int = 400,
            max_strides: int | None = None) -> Animation:
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter
    from matplotlib.figure import Figure

    if max_frames < 1 or fps < 1:
        raise DriftlessError("animate: --max-frames and --fps must be >= 1")
    sk, torso, labels, com, strides = walk_frames(pipe, plan, max_strides=max_strides)
    idx = np.unique(np.linspace(0, len(sk) - 1, min(max_frames, len(sk))).round().astype(int))
    fig = Figure(figsize=(6, 5))
    ax = fig.add_subplot(111, projection="3d")
    if env is not None:
        for geom in env.inflated:
            xy = np.asarray(geom.exterior.coords)
            ax.plot(xy[:, 0], xy[:, 1], 0 * xy[:, 0], color="0.4", lw=1)
        ax.plot(*env.goal, 0, "ks", ms=6)
    path = plan.poses[:, :2]
    ax.plot(path[:, 0], path[:, 1], 0 * path[:, 0], "o", color="tab:red", ms=2, mfc="none")
    legs, = ax.plot([], [], [], "-o", color="tab:blue", lw=2, ms=3)
    body, = ax.plot([], [], [], "-", color="tab:gray", lw=4)
    trail, = ax.plot([], [], [], "-", color="tab:blue", lw=0.8)

    def draw(i):
        k = idx[i]
        s = sk[k]
        legs.set_data_3d(s[:, 0], s[:, 1], s[:, 2])
        body.set_data_3d(torso[k][:, 0], torso[k][:, 1], torso[k][:, 2])
        trail.set_data_3d(com[:k + 1, 0], com[:k + 1, 1], 0 * com[:k + 1, 0])
        c = com[k]
        ax.set_xlim(c[0] - 1.5, c[0] + 1.5)
        ax.set_ylim(c[1] - 1.5, c[1] + 1.5)
        ax.set_zlim(0, 1.6)
        ax.set_title(f"frame {i + 1}/{len(idx)} - {labels[k]}", fontsize=9)
        return legs, body, trail

    anim = FuncAnimation(fig, draw, frames=len(idx), blit=False)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".part.gif")
    anim.save(tmp, writer=PillowWriter(fps=fps))
    tmp.replace(out)
    mp4 = None
    if shutil.which("ffmpeg"):
        mp4 = out.with_suffix(".mp4")
        anim.save(mp4, writer=FFMpegWriter(fps=fps))
    return Animation(out, mp4, len(idx), strides)
