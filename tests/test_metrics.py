import numpy as np
import pytest

from ergoloc.experiments.metrics import (
    intervals_overlap,
    model_scores,
    objects_found,
    pose_errors,
    time_to_converge,
    wilson_interval,
)


def test_model_scores_perfect_and_inverted():
    occ = np.zeros((10, 10), dtype=bool)
    occ[2:5, 3:7] = True
    perfect = model_scores(occ.astype(float), occ)
    assert perfect == {"auc": 1.0, "iou": 1.0, "brier": 0.0}
    inverted = model_scores(1.0 - occ, occ)
    assert inverted["auc"] == 0.0 and inverted["iou"] == 0.0 and inverted["brier"] == 1.0


def test_model_scores_brier_of_constant():
    occ = np.zeros(100, dtype=bool)
    occ[:20] = True
    s = model_scores(np.full(100, 0.2), occ)
    assert s["auc"] == 0.5
    assert s["brier"] == pytest.approx(0.2 * 0.8 ** 2 + 0.8 * 0.2 ** 2)


def test_model_scores_single_class_has_no_auc():
    assert model_scores(np.zeros(4), np.zeros(4, dtype=bool))["auc"] is None


def test_objects_found_counts_distinct_objects():
    idx = np.array([-1, 0, 0, 2, 1, 2])
    contact = np.array([False, True, True, True, False, False])
    assert objects_found(idx, contact, 3) == 2


def test_pose_errors_wrap_rotation():
    trans, rot = pose_errors([0.53, 0.64, np.pi - 0.01], [0.5, 0.6, -np.pi + 0.02])
    assert trans == pytest.approx(0.05)
    assert rot == pytest.approx(0.03)


def test_time_to_converge():
    t = np.arange(6.0)
    tr = np.array([0.5, 0.01, 0.2, 0.01, 0.02, 0.01])
    rot = np.zeros(6)
    assert time_to_converge(t, tr, rot) == 3.0
    assert time_to_converge(t, tr[:3], rot[:3]) is None
    assert time_to_converge(t, np.zeros(6), rot) == 0.0


def test_wilson_interval_known_values():
    lo, hi = wilson_interval(8, 10)
    assert lo == pytest.approx(0.4902, abs=1e-4) and hi == pytest.approx(0.9433, abs=1e-4)
    assert wilson_interval(0, 0) == (0.0, 1.0)
    assert intervals_overlap((0.1, 0.5), (0.4, 0.9)) and not intervals_overlap((0, 0.3), (0.4, 1))
    with pytest.raises(ValueError, match="successes"):
        wilson_interval(3, 2)
