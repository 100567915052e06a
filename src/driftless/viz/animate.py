"""3D animation of a recorded walk (GIF; MP4 when ffmpeg exists): it draws the walk's own samples.

Stick figure of the biped (tibias, femurs, pelvis, torso) in world coordinates, obstacles drawn on
the ground, a camera that follows the CoM, and the frame counter and the stride's primitive in the
title.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..artifacts import atomic_write, check_output_path
from ..errors import ConfigError
from ..policy import Execution
from .figure import animation, new_figure
from .walk import walk_frames

GIF_MAX_FPS = 50  # a GIF's frame delay is a whole number of centiseconds, and 1 cs is played as 10


@dataclass(frozen=True)
class Animation:
    gif: Path | None
    mp4: Path | None
    frames: int
    strides: int


def check_animation(out: str | Path, fps: int, max_frames: int) -> Path:
    """The GIF or MP4 options, checked before any work.

    Args:
        out: the .gif or .mp4 file; fps: frames per second; max_frames: the most frames.
    Returns:
        The output path.
    Raises:
        ConfigError: a bad number, a GIF faster than GIF_MAX_FPS, an MP4 without ffmpeg.
    """
    for name, v in (("--max-frames", max_frames), ("--fps", fps)):
        if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= 100_000:
            raise ConfigError(f"animate: {name} must be an integer in [1, 100000], got {v!r}", name, v)
    out = check_output_path(out, (".gif", ".mp4"))
    if out.suffix.lower() == ".gif" and fps > GIF_MAX_FPS:
        raise ConfigError(f"animate: --fps {fps}: a GIF plays at most {GIF_MAX_FPS} frames per second (its frame "
                          "delay is in hundredths of a second, and browsers slow delays under 0.02 s to 0.1 s); "
                          f"give --fps {GIF_MAX_FPS} or less, or write an .mp4", "--fps", fps)
    if out.suffix.lower() == ".mp4" and not shutil.which("ffmpeg"):
        raise ConfigError(f"{out}: writing MP4 needs ffmpeg, which is not installed; write a .gif", str(out))
    return out


def animate(execution: Execution, plan, env, names, out: str | Path, fps: int = 20, max_frames: int = 400,
            max_strides: int | None = None) -> Animation:
    """A 3D stick-figure animation of a recorded walk.

    Args:
        execution: the walk (``policy.run``'s record).
        plan: the first Plan it follows; env: its Environment (obstacles drawn), or None.
        names: the primitives' names.
        out: the output file, .gif (an MP4 beside it too when ffmpeg exists) or .mp4.
        fps: frames per second (>= 1); max_frames: the most frames (>= 1).
        max_strides: animate only the first strides (>= 1, None: all).
    Returns:
        Animation.
    Raises:
        ConfigError: a bad number or output path; DriftlessError: nothing to animate.
    """
    mpl_animation = animation()
    out = check_animation(out, fps, max_frames)
    w = walk_frames(execution, max_strides)
    sk, torso, com = w.skeleton, w.torso, w.com
    labels = [f"stride {k + 1}/{w.strides}: {names[w.primitives[k]]}" for k in w.stride]
    idx = np.unique(np.linspace(0, len(sk) - 1, min(max_frames, len(sk))).round().astype(int))
    fig = new_figure(figsize=(6, 5))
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

    anim = mpl_animation.FuncAnimation(fig, draw, frames=len(idx), blit=False)
    gif = mp4 = None
    if out.suffix.lower() == ".gif":
        gif = atomic_write(out, lambda tmp: anim.save(tmp, writer=mpl_animation.PillowWriter(fps=fps)))
        if shutil.which("ffmpeg"):
            mp4 = atomic_write(out.with_suffix(".mp4"), lambda tmp: anim.save(tmp, writer=mpl_animation.FFMpegWriter(fps=fps)))
    else:
        mp4 = atomic_write(out, lambda tmp: anim.save(tmp, writer=mpl_animation.FFMpegWriter(fps=fps)))
    return Animation(gif, mp4, len(idx), w.strides)
