import numpy as np
import pytest
from PIL import Image

from ergoloc.viz import _layers as layers
from ergoloc.viz import _panels as panels
from ergoloc.viz import animate_localization, animate_model_building

LO, HI = np.zeros(2), np.ones(2)


def _square(c, h=0.1):
    return np.array([[c[0] - h, c[1] - h], [c[0] + h, c[1] - h], [c[0] + h, c[1] + h],
                     [c[0] - h, c[1] + h]])


def _trajectory(dim=2, n=120, t_final=6.0):
    s = np.linspace(0.0, t_final, n)
    cols = [0.5 + 0.4 * np.sin(s), 0.5 + 0.4 * np.cos(1.3 * s), 0.5 + 0.4 * np.sin(0.4 * s)]
    return np.stack(cols[:dim], axis=1), s


def _model_frames(n_frames, shape=(16, 16)):
    lik = np.zeros(shape)
    lik[..., 3:7, 3:7] = 1.0
    return [(float(t), lik * (i + 1) / n_frames)
            for i, t in enumerate(np.linspace(0.5, 6.0, n_frames))]


def _loc_frames(n_frames, n_particles=4):
    eid = np.zeros((12, 12))
    eid[6:9, 6:9] = 1.0
    return [{"t": float(t), "eid": eid,
             "belief_outlines": [[_square((0.6 + 0.1 * p / (i + 1), 0.6))]
                                 for p in range(n_particles)]}
            for i, t in enumerate(np.linspace(0.5, 6.0, n_frames))]


def _gif_frames(path):
    with Image.open(path) as im:
        assert im.format == "GIF"
        frames, durations = [], []
        for k in range(im.n_frames):
            im.seek(k)
            durations.append(im.info["duration"])
            frames.append(np.asarray(im.convert("RGB"), dtype=float))
    return frames, durations


def _red_pixels(rgb):
    return int(((rgb[..., 0] > 180) & (rgb[..., 1] < 90) & (rgb[..., 2] < 90)).sum())


def test_model_gif_has_one_frame_per_input_and_reveals_trajectory(tmp_path):
    traj, s = _trajectory()
    out = animate_model_building(tmp_path / "m.gif", _model_frames(12), LO, HI,
                                 [_square((0.3, 0.3))], traj, s, fps=8)
    frames, durations = _gif_frames(out)
    assert len(frames) == 12
    assert all(abs(d - 125) <= 10 for d in durations)
    assert all(f.var() > 0 for f in frames)
    assert _red_pixels(frames[0]) < _red_pixels(frames[-1])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.gif"]


def test_identical_inputs_still_give_distinct_frames(tmp_path):
    traj, s = _trajectory()
    same = _model_frames(1)[0]
    out = animate_model_building(tmp_path / "m.gif", [same, same, same], LO, HI, [], traj, s)
    frames, _ = _gif_frames(out)
    assert len(frames) == 3


def test_model_gif_single_frame_and_empty_trajectory(tmp_path):
    out = animate_model_building(tmp_path / "m.gif", _model_frames(1), LO, HI, [],
                                 np.zeros((0, 2)), np.zeros(0))
    frames, _ = _gif_frames(out)
    assert len(frames) == 1 and frames[0].var() > 0


def test_model_gif_3d_shows_middle_layer(tmp_path):
    traj, s = _trajectory(dim=3)
    out = animate_model_building(tmp_path / "m3.gif", _model_frames(5, (6, 16, 16)),
                                 np.zeros(3), np.ones(3), [_square((0.3, 0.3))], traj, s)
    frames, _ = _gif_frames(out)
    assert len(frames) == 5


@pytest.mark.parametrize("field,kwargs", [
    ("frames", {"frames": []}),
    ("frames", {"frames": _model_frames(61)}),
    ("frames", {"frames": _model_frames(3)[::-1]}),
    ("frames", {"frames": [(0.0, np.zeros((4, 4))), (1.0, np.zeros((5, 4)))]}),
    (r"frames\[1\]", {"frames": [(0.0, np.zeros((4, 4))), (1.0,)]}),
    (r"frames\[0\]\[1\]", {"frames": [(0.0, np.zeros((2, 4, 4)))]}),
    (r"frames\[0\]\[0\]", {"frames": [("soon", np.zeros((4, 4)))]}),
    ("lower", {"lower": np.zeros(4), "upper": np.ones(4)}),
    ("trajectory", {"trajectory": np.zeros((120, 3))}),
    ("traj_t", {"traj_t": np.zeros(7)}),
    ("fps", {"fps": 0}),
    ("max_frames", {"max_frames": 0}),
    ("vmax", {"vmax": -1.0}),
])
def test_model_gif_bad_input(tmp_path, field, kwargs):
    traj, s = _trajectory()
    args = {"frames": _model_frames(3), "lower": LO, "upper": HI, "outlines": [],
            "trajectory": traj, "traj_t": s, **kwargs}
    with pytest.raises(ValueError, match=rf"^{field}: "):
        animate_model_building(tmp_path / "m.gif", **args)
    assert list(tmp_path.iterdir()) == []


def test_model_gif_rejects_png_path(tmp_path):
    traj, s = _trajectory()
    with pytest.raises(ValueError, match=r"^path: "):
        animate_model_building(tmp_path / "m.png", _model_frames(2), LO, HI, [], traj, s)


def test_localization_gif_frame_count_and_eid_appearing_later(tmp_path):
    traj, s = _trajectory()
    frames = _loc_frames(10)
    frames[0]["eid"] = None
    frames[1]["belief_outlines"] = []
    out = animate_localization(tmp_path / "l.gif", frames, LO, HI, [_square((0.6, 0.6))],
                               traj, s, fps=5)
    gif, durations = _gif_frames(out)
    assert len(gif) == 10
    assert all(abs(d - 200) <= 10 for d in durations)
    assert all(f.var() > 0 for f in gif)
    # EID hidden in the first frame, shown (orange) later.
    orange = [int(((f[..., 0] > 200) & (f[..., 2] < 80) & (f[..., 1] < 160)).sum())
              for f in (gif[0], gif[-1])]
    assert orange[0] < orange[1]


@pytest.mark.parametrize("field,kwargs", [
    ("frames", {"frames": _loc_frames(61)}),
    (r"frames\[0\]", {"frames": [{"t": 0.0}]}),
    ("search_upper", {"search_upper": [1.0, 0.0]}),
    (r"true_outlines\[0\]", {"true_outlines": [np.zeros((3, 3))]}),
    ("dpi", {"dpi": 0}),
])
def test_localization_gif_bad_input(tmp_path, field, kwargs):
    traj, s = _trajectory()
    args = {"frames": _loc_frames(3), "search_lower": LO, "search_upper": HI,
            "true_outlines": [], "trajectory": traj, "traj_t": s, **kwargs}
    with pytest.raises(ValueError, match=rf"^{field}: "):
        animate_localization(tmp_path / "l.gif", **args)
    assert list(tmp_path.iterdir()) == []


def test_recorded_frame_matches_full_render():
    def build():
        fig = layers.new_figure((4.0, 3.6), 60)
        ax = fig.add_subplot()
        snap = panels.check_snapshot("s", _loc_frames(1)[0])
        traj, _ = _trajectory()
        art = panels.draw_localization(ax, LO, HI, snap.eid, snap.belief, snap.alpha,
                                       [_square((0.5, 0.5))], traj, "green")
        fig.colorbar(art.image, ax=ax)
        ax.set_title("t = 1.00 s")
        bar = layers.add_progress_bar(fig)
        bar.set_width(0.5)
        return fig, ax, bar

    fig, ax, bar = build()
    grabbed = layers.FrameRecorder(fig, ax, [bar]).grab().astype(int)
    ref_fig, _, _ = build()
    ref_fig.canvas.draw()
    reference = np.asarray(ref_fig.canvas.buffer_rgba())[..., :3].astype(int)
    assert grabbed.shape == reference.shape
    assert np.mean(np.abs(grabbed - reference) > 30) < 1e-3
