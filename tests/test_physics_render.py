import math
import warnings

import numpy as np
import pytest

from ergoloc.world.physics.render import project, render_animation
from ergoloc.world.physics.scene import build_scene, camera_height

BOX = np.array([[0.6, 0.4], [0.8, 0.4], [0.8, 0.6], [0.6, 0.6]])


def _qpos(k):
    q = np.zeros((k, 7))
    q[:, 0] = np.linspace(0.2, 0.5, k)
    q[:, 1] = 0.5
    q[:, 2] = 0.0365
    q[:, 3] = 1.0
    return q


def test_projection_pinhole_geometry():
    size = (320, 240)
    px = project([[0.5, 0.5]], [0.5, 0.5], 2.0, 0.0, size, 45.0)
    np.testing.assert_allclose(px, [[160.0, 120.0]])
    edge = 2.0 * math.tan(math.radians(22.5))
    px = project([[0.5, 0.5 + edge], [0.5 + edge, 0.5]], [0.5, 0.5], 2.0, 0.0, size, 45.0)
    np.testing.assert_allclose(px, [[160.0, 0.0], [280.0, 120.0]])
    h = camera_height([0.5, 0.5], 320 / 240)
    corner = project([[1.0, 1.0]], [0.5, 0.5], h, 0.0, size, 45.0)[0]
    assert 0 < corner[0] < 320 and 0 <= corner[1] < 240


def test_render_animation_validates_inputs(tmp_path):
    scene = build_scene([BOX], [0, 0], [1, 1], [0.2, 0.5])
    with pytest.raises(ValueError, match="qpos"):
        render_animation(scene, np.zeros((3, 3)), tmp_path / "a.gif")
    with pytest.raises(ValueError, match="readings"):
        render_animation(scene, _qpos(3), tmp_path / "a.gif", readings=[0, 1])
    with pytest.raises(ValueError, match="stride"):
        render_animation(scene, _qpos(3), tmp_path / "a.gif", stride=0)


def test_unknown_backend_skips_with_a_warning(tmp_path):
    pytest.importorskip("mujoco")
    scene = build_scene([BOX], [0, 0], [1, 1], [0.2, 0.5])
    with pytest.warns(RuntimeWarning, match="no headless OpenGL backend"):
        out = render_animation(scene, _qpos(2), tmp_path / "a.gif", backends=("nonsense",))
    assert out is None and not (tmp_path / "a.gif").exists()


def test_render_gif_headless(tmp_path):
    pytest.importorskip("mujoco")
    image = pytest.importorskip("PIL.Image")
    scene = build_scene([BOX], [0, 0], [1, 1], [0.2, 0.5])
    readings = np.array([0, 0, 1, 0, 0, 0])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        out = render_animation(
            scene, _qpos(6), tmp_path / "run.gif", readings=readings, size=(96, 72), fps=10
        )
    if out is None:
        pytest.skip("no headless OpenGL backend (EGL/OSMesa) on this machine")
    with image.open(out) as gif:
        assert gif.n_frames == 6
        assert gif.size == (96, 72)
        gif.seek(5)
        rgb = np.asarray(gif.convert("RGB"), dtype=int)
    red = (rgb[..., 0] > 180) & (rgb[..., 1] < 80) & (rgb[..., 2] < 80)
    assert red.any()
