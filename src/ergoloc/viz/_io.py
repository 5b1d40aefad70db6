"""Atomic writing of static figures and GIF animations.

A file is first written to a hidden temporary sibling in the destination
directory and then renamed over the destination (``os.replace``), so a reader
never sees a half-written file, and a failure leaves no file behind and an
existing destination untouched.

GIF frames are reduced to one shared 256-colour palette (median cut over the
first, middle and last frames, no dithering) so colours do not flicker from
frame to frame.  GIF stores frame durations in units of 10 ms.

Recommended import::

    from ergoloc.viz._io import output_path, save_figure, save_gif
"""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import BinaryIO

import numpy as np
from matplotlib.figure import Figure
from PIL import Image

STATIC_SUFFIXES = (".png", ".pdf", ".svg")
GIF_SUFFIXES = (".gif",)


def output_path(path: str | os.PathLike, suffixes: Sequence[str]) -> Path:
    """Validate a destination path: allowed suffix, existing parent, not a directory."""
    if not isinstance(path, str | os.PathLike):
        raise ValueError(f"path: must be a str or os.PathLike, got {type(path).__name__}")
    out = Path(path)
    if out.suffix.lower() not in suffixes:
        raise ValueError(f"path: suffix must be one of {', '.join(suffixes)}, got "
                         f"{out.suffix!r}")
    if not out.parent.is_dir():
        raise ValueError(f"path: parent directory {str(out.parent)!r} does not exist")
    if out.is_dir():
        raise ValueError(f"path: {str(out)!r} is a directory")
    return out


def atomic_write(path: Path, write: Callable[[BinaryIO], None]) -> Path:
    """Call ``write(file)`` on a temporary sibling of ``path``, then rename it to ``path``.

    The temporary file is removed if ``write`` raises; the exception propagates.
    """
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(6)}.tmp")
    try:
        with open(tmp, "xb") as fh:
            write(fh)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    return path


def save_figure(fig: Figure, path: Path, title: str | None = None) -> Path:
    """Write ``fig`` atomically in the format given by the suffix, then clear it.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : pathlib.Path
        A destination checked by :func:`output_path`.
    title : str, optional
        Figure title (``suptitle``) set before writing.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    if title is not None:
        fig.suptitle(title)
    fmt = path.suffix.lower().lstrip(".")
    try:
        return atomic_write(path, lambda fh: fig.savefig(fh, format=fmt))
    finally:
        fig.clear()


def _shared_palette(frames: Sequence[np.ndarray]) -> Image.Image:
    picks = sorted({0, len(frames) // 2, len(frames) - 1})
    mosaic = Image.fromarray(np.concatenate([frames[i] for i in picks], axis=0))
    return mosaic.quantize(colors=256, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)


def save_gif(frames: Sequence[np.ndarray], path: Path, fps: float) -> Path:
    """Write RGB frames ``(H, W, 3) uint8`` as a looping GIF at ``fps`` frames per second.

    Consecutive identical frames are merged by the GIF encoder; callers that
    need an exact frame count must make every frame differ (the animations in
    this package draw a progress bar for that).
    """
    if len(frames) == 0:
        raise ValueError("frames: need at least one frame")
    palette = _shared_palette(frames)
    images = [Image.fromarray(f).quantize(palette=palette, dither=Image.Dither.NONE)
              for f in frames]
    duration = max(10, round(1000.0 / fps))

    def write(fh: BinaryIO) -> None:
        images[0].save(fh, format="GIF", save_all=True, append_images=images[1:],
                       duration=duration, loop=0)

    return atomic_write(path, write)
