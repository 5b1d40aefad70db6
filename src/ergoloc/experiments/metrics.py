"""Scores of the two stages and of comparisons.

Stage 1 (paper Sec. VII-A) scores the learned contact likelihood p(y=1|s) on
a uniform grid of the domain against the ground-truth occupancy: ROC AUC,
intersection over union of ``{p >= 0.5}`` and the Brier score.  Stage 2
(Sec. VII-B) scores the pose estimate against the true transform: translation
error ``||t_est - t||`` and the wrapped rotation error ``|wrap(phi_est - phi)|``
(in SE(3) the geodesic angle of ``R_est^T R_true``).
Comparisons report success rates with Wilson score intervals.

Recommended import::

    from ergoloc.experiments.metrics import model_scores, pose_errors, wilson_interval
"""

from __future__ import annotations

import math

import numpy as np
from sklearn.metrics import roc_auc_score

from ergoloc.world.transform import wrap_angle
from ergoloc.world.transform3 import rotation_error

#: Success tolerances of a localization run (translation, rotation in rad).
SUCCESS_TOLERANCE = (0.05, 0.1)
#: Success tolerances of a localization in SE(3) (translation, geodesic angle in rad).
SUCCESS_TOLERANCE_3D = (0.05, 0.15)


def success_tolerance(dim: int) -> tuple[float, float]:
    """The success tolerances of a localization in a ``dim``-D scenario (2 or 3)."""
    return SUCCESS_TOLERANCE if dim == 2 else SUCCESS_TOLERANCE_3D


def model_scores(likelihood: np.ndarray, occupancy: np.ndarray) -> dict[str, float | None]:
    """ROC AUC, IoU and Brier score of a likelihood grid against occupancy.

    Parameters
    ----------
    likelihood : ndarray of float, any shape
        p(y=1|s) at the grid cells, values in [0, 1].
    occupancy : ndarray of bool, same shape
        Ground truth: True where the cell centre lies inside an object.

    Returns
    -------
    dict
        ``auc`` (None when the occupancy has a single class), ``iou`` of the
        set ``{p >= 0.5}`` against the occupied set, and ``brier``, the mean
        squared difference between p and the occupancy indicator.
    """
    p = np.asarray(likelihood, dtype=float).reshape(-1)
    occ = np.asarray(occupancy, dtype=bool).reshape(-1)
    if p.shape != occ.shape:
        raise ValueError(f"occupancy: shape {occupancy.shape} does not match likelihood "
                         f"{likelihood.shape}")
    auc = float(roc_auc_score(occ, p)) if 0 < occ.sum() < occ.size else None
    pred = p >= 0.5
    union = np.logical_or(pred, occ).sum()
    iou = float(np.logical_and(pred, occ).sum() / union) if union else 1.0
    brier = float(np.mean((p - occ) ** 2))
    return {"auc": auc, "iou": iou, "brier": brier}


def objects_found(object_index: np.ndarray, true_contact: np.ndarray, n_objects: int) -> int:
    """Number of objects with at least one true contact.

    Parameters
    ----------
    object_index : ndarray of int, shape (N,)
        Index of the object containing (or touched at) each sample, -1 for none.
    true_contact : ndarray of bool, shape (N,)
        Noise-free contact indicator of each sample.
    n_objects : int
    """
    idx = np.asarray(object_index)[np.asarray(true_contact, dtype=bool)]
    idx = idx[(idx >= 0) & (idx < n_objects)]
    return int(np.unique(idx).size)


def pose_errors(theta_est, theta_true) -> tuple[np.ndarray, np.ndarray]:
    """Translation and wrapped rotation errors.

    Parameters
    ----------
    theta_est : array_like, shape (k,) or (T, k)
        SE(2) poses (k = 3) or SE(3) poses ``(t, r)`` (k = 6).
    theta_true : array_like, shape (k,)

    Returns
    -------
    translation_error, rotation_error : ndarray, shape () or (T,)
        SE(3): the geodesic angle of ``R_est^T R_true``.
    """
    est = np.asarray(theta_est, dtype=float)
    true = np.asarray(theta_true, dtype=float)
    if true.shape == (6,):
        return np.linalg.norm(est[..., :3] - true[:3], axis=-1), rotation_error(est, true)
    trans = np.linalg.norm(est[..., :2] - true[:2], axis=-1)
    rot = np.abs(wrap_angle(est[..., 2] - true[2]))
    return trans, rot


def time_to_converge(t, translation_error, rotation_error, tol_translation=0.05,
                     tol_rotation=0.1) -> float | None:
    """First time after which both errors stay within their tolerances.

    Returns None when the errors are not within tolerance at the last sample.
    """
    t = np.asarray(t, dtype=float)
    ok = (np.asarray(translation_error) <= tol_translation) & (
        np.asarray(rotation_error) <= tol_rotation)
    if ok.size == 0 or not ok[-1]:
        return None
    bad = np.flatnonzero(~ok)
    return float(t[0] if bad.size == 0 else t[bad[-1] + 1])


def wilson_interval(successes: int, trials: int, z: float = 1.959963984540054
                    ) -> tuple[float, float]:
    """95 % Wilson score interval of a binomial proportion.

    Returns (0, 1) for zero trials.
    """
    if trials < 0 or successes < 0 or successes > trials:
        raise ValueError(f"successes: must be in [0, trials], got {successes} of {trials}")
    if trials == 0:
        return 0.0, 1.0
    p = successes / trials
    denom = 1.0 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denom
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


def intervals_overlap(a: tuple[float, float], b: tuple[float, float]) -> bool:
    """Whether two closed intervals overlap."""
    return a[0] <= b[1] and b[0] <= a[1]


def paired_tests(success_a, success_b, time_a, time_b) -> dict:
    """Paired comparison of two controllers run on the same trials.

    Parameters
    ----------
    success_a, success_b : array_like of bool, shape (n,)
        Success of each controller on trial ``i``.
    time_a, time_b : array_like of float, shape (n,)
        Time to converge on trial ``i``; a run that never converged carries
        its run duration (censored at the end, so it counts as slowest).

    Returns
    -------
    dict
        ``mcnemar``: the exact McNemar test on success, ``a_only`` and
        ``b_only`` (discordant trials), two-sided ``p_value`` (binomial on the
        discordant pairs; 1.0 when there are none) and ``better`` (``"a"``,
        ``"b"`` or ``"tie"``); ``wilcoxon``: the signed-rank test on time to
        converge, ``n`` (pairs with a nonzero difference), ``median_difference_s``
        (median of ``time_a - time_b``), two-sided ``p_value`` (None with no
        nonzero difference) and ``faster`` (``"a"``, ``"b"`` or ``"tie"``).
    """
    from scipy.stats import binomtest, wilcoxon

    sa, sb = np.asarray(success_a, dtype=bool), np.asarray(success_b, dtype=bool)
    ta, tb = np.asarray(time_a, dtype=float), np.asarray(time_b, dtype=float)
    if not (sa.shape == sb.shape == ta.shape == tb.shape) or sa.ndim != 1:
        raise ValueError(f"success_b: the four paired arrays must have one common length, got "
                         f"{sa.shape}, {sb.shape}, {ta.shape}, {tb.shape}")
    a_only, b_only = int(np.sum(sa & ~sb)), int(np.sum(~sa & sb))
    p_success = 1.0 if a_only + b_only == 0 else float(
        binomtest(a_only, a_only + b_only, 0.5).pvalue)
    diff = ta - tb
    nonzero = diff[diff != 0]
    p_time = None if nonzero.size == 0 else float(wilcoxon(nonzero).pvalue)
    median = float(np.median(diff)) if diff.size else 0.0
    return {
        "mcnemar": {"a_only": a_only, "b_only": b_only, "p_value": p_success,
                    "better": _side(a_only - b_only, "a", "b")},
        "wilcoxon": {"n": int(nonzero.size), "median_difference_s": median,
                     "p_value": p_time, "faster": _side(-median, "a", "b")},
    }


def describe_paired(a: str, b: str, tests: dict) -> str:
    """One Markdown sentence for the result of :func:`paired_tests` between ``a`` and ``b``."""
    m, w = tests["mcnemar"], tests["wilcoxon"]
    name = {"a": a, "b": b, "tie": "neither"}
    p_time = "-" if w["p_value"] is None else f"{w['p_value']:.3g}"
    return (f"{a} vs {b}: exact McNemar on success p = {m['p_value']:.3g} ({m['a_only']} "
            f"trials only {a} succeeded, {m['b_only']} only {b}; better: {name[m['better']]}); "
            f"Wilcoxon signed-rank on time to converge p = {p_time} over {w['n']} pairs, "
            f"median difference {w['median_difference_s']:.1f} s (faster: "
            f"{name[w['faster']]}).")


def _side(value: float, positive: str, negative: str) -> str:
    return positive if value > 0 else negative if value < 0 else "tie"
