import os
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from ergoloc.viz._io import GIF_SUFFIXES, STATIC_SUFFIXES, atomic_write, output_path, save_gif


def test_atomic_write_replaces_destination_and_leaves_no_temp(tmp_path):
    dest = tmp_path / "a.png"
    dest.write_bytes(b"old")
    atomic_write(dest, lambda fh: fh.write(b"new"))
    assert dest.read_bytes() == b"new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png"]


def test_atomic_write_failure_keeps_old_file_and_removes_temp(tmp_path):
    dest = tmp_path / "a.png"
    dest.write_bytes(b"old")

    def broken(fh):
        fh.write(b"partial")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        atomic_write(dest, broken)
    assert dest.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png"]


def test_atomic_write_failure_without_destination_leaves_nothing(tmp_path):
    def broken(fh):
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError):
        atomic_write(tmp_path / "b.gif", broken)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("name", ["fig.jpg", "fig", "fig.gif.bak"])
def test_output_path_rejects_suffix(tmp_path, name):
    with pytest.raises(ValueError, match=r"^path: suffix must be one of"):
        output_path(tmp_path / name, STATIC_SUFFIXES)


def test_output_path_accepts_upper_case_suffix(tmp_path):
    assert output_path(tmp_path / "FIG.PNG", STATIC_SUFFIXES) == tmp_path / "FIG.PNG"


def test_output_path_rejects_missing_parent_and_directory(tmp_path):
    with pytest.raises(ValueError, match=r"^path: parent directory"):
        output_path(tmp_path / "missing" / "a.gif", GIF_SUFFIXES)
    (tmp_path / "d.gif").mkdir()
    with pytest.raises(ValueError, match=r"^path: .* is a directory"):
        output_path(tmp_path / "d.gif", GIF_SUFFIXES)
    with pytest.raises(ValueError, match=r"^path: must be a str"):
        output_path(3, GIF_SUFFIXES)


def test_save_gif_keeps_distinct_frames_and_colours(tmp_path):
    frames = []
    for i in range(5):
        f = np.full((20, 30, 3), 255, dtype=np.uint8)
        f[:, : 6 * (i + 1)] = (200, 30, 30)
        frames.append(f)
    out = save_gif(frames, tmp_path / "a.gif", fps=10)
    with Image.open(out) as im:
        assert im.n_frames == 5
        assert im.info["duration"] == 100
        im.seek(2)
        rgb = np.asarray(im.convert("RGB"))
    np.testing.assert_array_equal(rgb, frames[2])


def test_save_gif_rejects_no_frames(tmp_path):
    with pytest.raises(ValueError, match=r"^frames:"):
        save_gif([], tmp_path / "a.gif", fps=10)
    assert list(tmp_path.iterdir()) == []


def test_rendering_never_touches_pyplot(tmp_path):
    code = (
        "import sys\n"
        "import numpy as np\n"
        "from ergoloc.viz import plot_likelihood_map\n"
        f"plot_likelihood_map({str(tmp_path / 'm.png')!r}, np.eye(4), [0, 0], [1, 1], [], [])\n"
        "assert 'matplotlib.pyplot' not in sys.modules\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    subprocess.run([sys.executable, "-c", code], check=True, env=env, timeout=120)
    assert (tmp_path / "m.png").stat().st_size > 0
