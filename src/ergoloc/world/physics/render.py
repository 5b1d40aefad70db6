"""Headless animation of a MuJoCo run to a GIF (paper Fig. 7-8 style).

MuJoCo picks its OpenGL backend once, when :mod:`mujoco` is first imported,
from the ``MUJOCO_GL`` environment variable.  To render headless without
touching the calling process, :func:`render_animation` renders in a child
Python process with ``MUJOCO_GL`` (and ``PYOPENGL_PLATFORM``) set to each
backend in turn: ``egl`` first (GPU or Mesa's software EGL), then ``osmesa``.
If none works, no file is written, a one-line warning says so, and ``None``
is returned.

The view is a straight-down perspective camera over the arena centre, at
the height where the domain (plus a margin) just fills the image.  On top of
the rendered frames the robot's path so far is drawn as a line and the
positions of reported collisions as red dots, projected with the same
pinhole model (vertical field of view ``fovy``; a point at height ``z`` and
horizontal offset ``d`` from the centre lands ``f d / (H - z)`` pixels from
the image centre, ``f = (h / 2) / tan(fovy / 2)``).

Recommended import::

    from ergoloc.world.physics.render import render_animation
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np

from ergoloc.validation import check_integer, check_positive
from ergoloc.world.physics.scene import CAMERA, camera_height

BACKENDS = ("egl", "osmesa")


def project(points, centre, height: float, z: float, size: tuple[int, int], fovy_deg: float):
    """Pixel coordinates of world points seen by the down-looking camera.

    Parameters
    ----------
    points : array_like, shape (N, 2)
        World x-y positions (m).
    centre : array_like, shape (2,)
        Camera x-y position (m).
    height : float
        Camera height (m).
    z : float
        Height of the points (m).
    size : (width, height)
        Image size (pixels).
    fovy_deg : float
        Vertical field of view (degrees).

    Returns
    -------
    ndarray, shape (N, 2)
        Column, row (pixels; row 0 at the top).
    """
    w, h = size
    f = 0.5 * h / math.tan(math.radians(fovy_deg) / 2.0)
    d = (np.asarray(points, dtype=float) - np.asarray(centre, dtype=float)) * (f / (height - z))
    return np.c_[0.5 * w + d[:, 0], 0.5 * h - d[:, 1]]


def _render_frames(job_path: str) -> None:
    """Child-process entry point: render the job in ``job_path`` to its GIF."""
    import mujoco
    from PIL import Image, ImageDraw

    job = np.load(job_path)
    xml = str(job["xml"])
    qpos = job["qpos"]
    objects_pose = job["objects_pose"]
    readings = job["readings"]
    w, h = (int(v) for v in job["size"])
    lower, upper = job["lower"], job["upper"]
    radius = float(job["radius"])
    scale = float(job["scale"])
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    cam_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, CAMERA)
    fovy = float(model.cam_fovy[cam_id])
    centre = 0.5 * (lower + upper)
    height = camera_height(0.5 * (upper - lower), w / h, fovy)
    model.cam_pos[cam_id] = (centre[0], centre[1], height)
    renderer = mujoco.Renderer(model, h, w)
    path_px = project(qpos[:, 0:2], centre, height, radius, (w, h), fovy)
    images = []
    for k in range(len(qpos)):
        data.qpos[:] = qpos[k]
        if model.nmocap:
            tx, ty, phi = objects_pose[k]
            data.mocap_pos[0] = (tx * scale, ty * scale, 0.0)
            data.mocap_quat[0] = (math.cos(phi / 2), 0.0, 0.0, math.sin(phi / 2))
        mujoco.mj_forward(model, data)
        renderer.update_scene(data, camera=cam_id)
        img = Image.fromarray(renderer.render())
        draw = ImageDraw.Draw(img)
        if k > 0:
            draw.line([tuple(p) for p in path_px[: k + 1]], fill=(60, 60, 60), width=1)
        for p in path_px[: k + 1][readings[: k + 1] > 0]:
            draw.ellipse([p[0] - 3, p[1] - 3, p[0] + 3, p[1] + 3], fill=(220, 30, 30))
        images.append(img.convert("P", palette=Image.Palette.ADAPTIVE))
    renderer.close()
    duration_ms = int(round(1000.0 / float(job["fps"])))
    images[0].save(
        str(job["out"]), save_all=True, append_images=images[1:], duration=duration_ms, loop=0
    )


def _render_with(backend: str, job: str, out: Path, package_root: str,
                 timeout: float) -> str | None:
    """Render the frames of ``job`` to ``out`` in a subprocess with one OpenGL backend;
    ``None`` on success, else the reason it failed (the last line of its error output)."""
    env = dict(os.environ, MUJOCO_GL=backend, PYOPENGL_PLATFORM=backend)
    env["PYTHONPATH"] = os.pathsep.join(
        p for p in (package_root, os.environ.get("PYTHONPATH", "")) if p
    )
    code = (
        "import sys; from ergoloc.world.physics.render import _render_frames; "
        "_render_frames(sys.argv[1])"
    )
    try:
        proc = subprocess.run(
            [sys.executable, "-c", code, job],
            env=env,
            capture_output=True,
            text=True,
            timeout=timeout,
        )
    except subprocess.TimeoutExpired:
        return "timed out"
    if proc.returncode == 0 and out.exists():
        return None
    lines = (proc.stderr or "").strip().splitlines()
    return lines[-1] if lines else "failed"


def _frame_arrays(qpos, readings, objects_pose) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The checked per-frame arrays of :func:`render_animation` (zeros for those not given)."""
    q = np.asarray(qpos, dtype=float)
    if q.ndim != 2 or q.shape[0] < 1 or q.shape[1] < 7:
        raise ValueError(f"qpos: must have shape (k, nq) with k >= 1, nq >= 7, got {q.shape}")
    y = np.zeros(len(q), dtype=int) if readings is None else np.asarray(readings, dtype=int)
    if y.shape != (len(q),):
        raise ValueError(f"readings: must have shape ({len(q)},), got {y.shape}")
    poses = (np.zeros((len(q), 3)) if objects_pose is None
             else np.asarray(objects_pose, dtype=float))
    if poses.shape != (len(q), 3):
        raise ValueError(f"objects_pose: must have shape ({len(q)}, 3), got {poses.shape}")
    return q, y, poses


def render_animation(
    scene,
    qpos,
    path,
    *,
    readings=None,
    objects_pose=None,
    fps: float = 20.0,
    size: tuple[int, int] = (320, 240),
    stride: int = 1,
    backends: tuple[str, ...] = BACKENDS,
    timeout: float = 300.0,
) -> Path | None:
    """Render a recorded run to an animated GIF, headless.

    Parameters
    ----------
    scene : Scene
        The scene the run was simulated in (``MujocoRobot.scene``).
    qpos : array_like, shape (k, nq)
        Generalized positions per frame (``MujocoRobot.run_record().log["qpos"]``).
    path : str or Path
        Output GIF file.
    readings : array_like, shape (k,), optional
        Collision readings per frame; reported collisions are marked.
    objects_pose : array_like, shape (k, 3), optional
        The objects' rigid motion per frame in a scene whose objects move
        (``MujocoRobot.run_record().log["objects_pose"]``); default none.
    fps : float
        Frames per second of the GIF (> 0).
    size : (width, height)
        Image size in pixels, at most the scene's offscreen buffer.
    stride : int
        Use every ``stride``-th frame (>= 1).
    backends : tuple of str
        OpenGL backends to try, in order.
    timeout : float
        Seconds allowed per backend attempt.

    Returns
    -------
    Path or None
        The GIF written, or ``None`` when no backend could render (a warning
        says why).
    """
    q, y, poses = _frame_arrays(qpos, readings, objects_pose)
    check_positive("fps", fps)
    check_integer("stride", stride, 1)
    w, h = (int(v) for v in size)
    if w < 16 or h < 16:
        raise ValueError(f"size: must be at least 16 x 16 pixels, got {size}")
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    package_root = str(Path(__file__).resolve().parents[3])
    errors = []
    with tempfile.TemporaryDirectory() as tmp:
        job = os.path.join(tmp, "job.npz")
        np.savez(
            job,
            xml=np.array(scene.xml),
            qpos=q[:: int(stride)],
            readings=y[:: int(stride)],
            objects_pose=poses[:: int(stride)],
            scale=np.array(scene.length_scale),
            size=np.array([w, h]),
            lower=scene.lower * scene.length_scale,
            upper=scene.upper * scene.length_scale,
            radius=np.array(scene.body.radius),
            fps=np.array(float(fps)),
            out=np.array(str(out)),
        )
        for backend in backends:
            error = _render_with(backend, job, out, package_root, timeout)
            if error is None:
                return out
            errors.append(f"{backend}: {error}")
    warnings.warn(
        "render_animation: no headless OpenGL backend works, animation skipped ("
        + "; ".join(errors)
        + ")",
        RuntimeWarning,
        stacklevel=2,
    )
    return None
