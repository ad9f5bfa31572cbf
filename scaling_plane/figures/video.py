"""The trajectory animation as an animated GIF or an MP4, for slides.

Each frame is the animation's figure at one step, without player controls, rendered to PNG
by kaleido (one Chromium session, `export`); Pillow assembles the GIF and imageio-ffmpeg
(which ships its own ffmpeg binary) encodes the MP4 as H.264.
"""

from __future__ import annotations

import importlib.util
import io
import os
import tempfile
from collections.abc import Callable, Mapping

import numpy as np

from ..analysis.simulate import PolicyRun
from ..model.surfaces import Plane
from . import export
from .theme import StyleLike, get_style

FORMATS = ("gif", "mp4")
MIME = {"gif": "image/gif", "mp4": "video/mp4"}
MAX_VIDEO_FRAMES = 2000


class VideoError(ValueError):
    """A video could not be made; the message says why in one line."""


def missing() -> str:
    """The packages a video needs that are not installed, as a sentence fragment ("" if none)."""
    return " and ".join(package for module, package in (("PIL", "Pillow"), ("imageio_ffmpeg", "imageio-ffmpeg"))
                        if importlib.util.find_spec(module) is None)


def frame_steps(plane: Plane, first: int = 0, last: int | None = None) -> np.ndarray:
    """The steps a video of `first`..`last` (inclusive) shows: one frame per step."""
    n = len(plane.scenario.workload.intensities)
    last = n - 1 if last is None else last
    if first > last:
        raise VideoError(f"steps {first}:{last}: the first step comes after the last")
    if not 0 <= first <= last < n:
        raise VideoError(f"steps {first}:{last} are outside the trace's 0:{n - 1}")
    if last - first + 1 > MAX_VIDEO_FRAMES:
        raise VideoError(f"{last - first + 1} frames is more than {MAX_VIDEO_FRAMES}; choose a shorter step range")
    return np.arange(first, last + 1)


def parse_steps(text: str, n_steps: int) -> tuple[int, int]:
    """`A:B` (either side may be left out) as the inclusive step range (first, last)."""
    try:
        a, _, b = text.partition(":")
        first = int(a) if a.strip() else 0
        last = int(b) if b.strip() else n_steps - 1
    except ValueError:
        raise VideoError(f"--steps takes A:B, two step numbers (got {text!r})") from None
    return first, last


def frames_png(plane: Plane, runs: Mapping[str, PolicyRun], steps: np.ndarray, style: StyleLike = "slides",
               progress: Callable[[int, int], None] | None = None) -> list[bytes]:
    """One PNG per step: the animation's figure at that step, no player controls."""
    from .trajectories import animated_trajectories  # plotly: only when drawing

    s = get_style(style)
    out = []
    for n, t in enumerate(steps):
        fig = animated_trajectories.spec(plane, runs, style=s, controls=False, step=int(t), steps=steps)
        out.append(export.figure_bytes(fig, "png", style=s))
        if progress is not None:
            progress(n + 1, len(steps))
    return out


def assemble(pngs: list[bytes], kind: str, fps: float) -> bytes:
    """Frames (PNG bytes) as an animated GIF or an H.264 MP4 at `fps` frames per second."""
    if kind not in FORMATS:
        raise VideoError(f"unknown video format {kind!r}; choose one of {', '.join(FORMATS)}")
    if not 0 < fps <= 60:
        raise VideoError(f"the frame rate must be between 1 and 60 per second (got {fps:g})")
    if missing():
        raise VideoError(f"{kind} export needs {missing()}: pip install 'scaling-plane[video]'")
    from PIL import Image

    images = [Image.open(io.BytesIO(p)).convert("RGB") for p in pngs]
    if kind == "gif":
        palette = [im.quantize(colors=255, method=Image.Quantize.MEDIANCUT) for im in images]
        buffer = io.BytesIO()
        palette[0].save(buffer, format="GIF", save_all=True, append_images=palette[1:], loop=0,
                        duration=round(1000 / fps), disposal=1, optimize=False)
        return buffer.getvalue()
    import imageio_ffmpeg

    w, h = images[0].size
    w2, h2 = w - w % 2, h - h % 2  # H.264 in yuv420p needs even sides
    fd, path = tempfile.mkstemp(suffix=".mp4")
    os.close(fd)
    try:
        writer = imageio_ffmpeg.write_frames(path, (w2, h2), fps=fps, codec="libx264", pix_fmt_in="rgb24",
                                             pix_fmt_out="yuv420p", macro_block_size=1, quality=8,
                                             output_params=["-movflags", "+faststart"])
        writer.send(None)
        for im in images:
            writer.send(np.ascontiguousarray(np.asarray(im)[:h2, :w2]).tobytes())
        writer.close()
        with open(path, "rb") as f:
            return f.read()
    finally:
        os.unlink(path)


def render(plane: Plane, runs: Mapping[str, PolicyRun], kind: str, fps: float = 4, first: int = 0,
           last: int | None = None, style: StyleLike = "slides",
           progress: Callable[[int, int], None] | None = None) -> bytes:
    """The animation from step `first` to `last` as a GIF or MP4, one frame per step."""
    if kind not in FORMATS:
        raise VideoError(f"unknown video format {kind!r}; choose one of {', '.join(FORMATS)}")
    if missing():
        raise VideoError(f"{kind} export needs {missing()}: pip install 'scaling-plane[video]'")
    steps = frame_steps(plane, first, last)
    return assemble(frames_png(plane, runs, steps, style, progress), kind, fps)
