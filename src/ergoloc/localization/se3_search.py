"""A randomized global search of SE(3) poses and the mixture proposal around its modes.

The planar filter's global kernel rests on a certified branch and bound over
(t_x, t_y, phi) (:mod:`ergoloc.localization.global_search`); over six
dimensions that is out of reach at run time.  In SE(3) the search is a
heuristic, and the moves stay exact because they are independence
Metropolis-Hastings proposals with a known density
(:class:`SE3ModeMixture`), whatever found the modes:

1. **candidates** on the contact set: for a few contacts of the history,
   poses from :class:`~ergoloc.localization.proposals.ContactProposal` (a
   model point under the contact, a rotation from the prior), plus the
   incumbents (the best particle, the last optimum);
2. **screening** by the log-likelihood of the history's contacts alone, the
   best ``keep`` then by the whole history's ``L_n``;
3. **polishing** of the best ``climbers`` by a shrinking random local search
   (tangent steps composed on the right, ``rounds`` rounds);
4. **modes**: the best poses at least a window apart (translation radius,
   geodesic angle), best first.

The mixture has, for each mode ``mu``, ``t ~ N(mu_t, s_t^2 I)`` and
``R = R_mu exp([delta]_x)``, ``delta ~ N(0, s_r^2 I)``, plus a share of the
prior.  Densities are in the prior's measure (Lebesgue in ``t``, the Haar
probability in ``R``): in exponential coordinates the Haar probability has
the density ``2 (1 - cos a) / (8 pi^2 a^2)``, ``a = |delta|``, so the
rotation component's density is ``N(delta) 8 pi^2 a^2 / (2 (1 - cos a))``
(the mass of ``delta`` beyond ``|delta| = pi`` is neglected; ``s_r`` is at
most 0.5 rad).

Recommended import::

    from ergoloc.localization.se3_search import SE3ModeMixture, SE3Search
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ergoloc.localization.estimate import mode_labels
from ergoloc.localization.mode_mixture import PoseMixture
from ergoloc.localization.prior3 import SE3Prior
from ergoloc.localization.proposals import ContactProposal
from ergoloc.world import transform3

_LOG_2PI = math.log(2.0 * math.pi)
_LOG_8PI2 = math.log(8.0 * math.pi ** 2)


@dataclass
class SE3SearchResult:
    """Outcome of :meth:`SE3Search.search` (the fields the filter reads of a planar
    :class:`~ergoloc.localization.global_search.SearchResult`).

    Attributes
    ----------
    polished : ndarray, shape (6,)
        The best pose found.
    polished_log_likelihood : float
        Its ``L_n``.
    modes : ndarray, shape (K, 6)
        Distinct good poses, best first (``modes[0]`` is ``polished``).
    mode_log_likelihood : ndarray, shape (K,)
    """

    polished: np.ndarray
    polished_log_likelihood: float
    modes: np.ndarray
    mode_log_likelihood: np.ndarray


class SE3Search:
    """The randomized search of the module docstring.

    Parameters
    ----------
    likelihood : ContactLikelihood
        Of a 3-D model.
    prior : SE3Prior
    proposal : ContactProposal
        Of the same model and prior.
    window : tuple of float
        Translation radius and geodesic angle (rad) that separate modes.
    candidates, keep, climbers, rounds, max_modes : int
        Candidate poses, poses scored on the whole history, poses polished,
        polishing rounds, most modes.
    """

    def __init__(self, likelihood, prior: SE3Prior, proposal: ContactProposal, window,
                 candidates: int = 20000, keep: int = 200, climbers: int = 20, rounds: int = 6,
                 max_modes: int = 8):
        self.likelihood, self.prior, self.proposal = likelihood, prior, proposal
        self.window = tuple(float(v) for v in window)
        self.candidates, self.keep, self.climbers = int(candidates), int(keep), int(climbers)
        self.rounds, self.max_modes = int(rounds), int(max_modes)

    def _score(self, theta, points, readings, counts) -> np.ndarray:
        """``L`` of poses over readings, ``-inf`` outside the prior."""
        out = np.full(theta.shape[0], -np.inf)
        keep = self.prior.contains(theta)
        if np.any(keep) and len(points):
            out[keep] = self.likelihood.log_likelihood(theta[keep], points, readings, counts)
        elif np.any(keep):
            out[keep] = 0.0
        return np.where(np.isfinite(out), out, -np.inf)

    def _candidates(self, points, readings, rng) -> np.ndarray:
        contacts = points[readings]
        if contacts.shape[0] == 0 or not self.proposal.available:
            return self.prior.sample(self.candidates, rng)
        chosen = contacts[rng.choice(contacts.shape[0], size=min(8, contacts.shape[0]),
                                     replace=False)]
        per = -(-self.candidates // chosen.shape[0])
        return np.concatenate([self.proposal.sample(c, per, rng)[0] for c in chosen])

    def _polish(self, theta, ll, history, rng) -> tuple[np.ndarray, np.ndarray]:
        """Shrinking random local search of each pose (best of 20 steps per round)."""
        steps = 20
        for r in range(self.rounds):
            scale = np.r_[np.full(3, 0.03), np.full(3, 0.1)] * 0.6 ** r
            moved = transform3.compose_right(np.repeat(theta, steps, axis=0),
                                             rng.normal(size=(theta.shape[0] * steps, 6))
                                             * scale)
            score = self._score(moved, *history).reshape(theta.shape[0], steps)
            best = np.argmax(score, axis=1)
            better = score[np.arange(theta.shape[0]), best] > ll
            theta = np.where(better[:, None], moved.reshape(theta.shape[0], steps, 6)[
                np.arange(theta.shape[0]), best], theta)
            ll = np.where(better, score[np.arange(theta.shape[0]), best], ll)
        return theta, ll

    def search(self, points, readings, counts, rng: np.random.Generator,
               incumbents=None) -> SE3SearchResult:
        """Search the history ``(points (H, 3), readings (H,), counts (H,))``.

        Parameters
        ----------
        rng : numpy.random.Generator
            Draws the candidates and the polishing steps.
        incumbents : array_like, shape (I, 6), optional
            Poses always considered (the best particle, the last optimum).
        """
        readings = np.asarray(readings, dtype=bool)
        theta = self._candidates(points, readings, rng)
        if incumbents is not None:
            theta = np.concatenate([np.asarray(incumbents, dtype=float).reshape(-1, 6), theta])
        c = readings
        screen = self._score(theta, points[c], readings[c], counts[c])
        top = np.argsort(-screen, kind="stable")[:self.keep]
        theta, ll = theta[top], self._score(theta[top], points, readings, counts)
        order = np.argsort(-ll, kind="stable")[:self.climbers]
        theta, ll = self._polish(theta[order], ll[order], (points, readings, counts), rng)
        order = np.argsort(-ll, kind="stable")
        theta, ll = theta[order], ll[order]
        finite = np.isfinite(ll)
        if not np.any(finite):
            return SE3SearchResult(theta[0], float(ll[0]), theta[:1], ll[:1])
        theta, ll = theta[finite], ll[finite]
        labels = mode_labels(theta, np.exp(ll - ll[0]) / np.sum(np.exp(ll - ll[0])),
                             self.window, min_share=1e-12, max_modes=self.max_modes)
        firsts = np.unique(labels, return_index=True)[1][:self.max_modes]
        firsts = np.sort(firsts)
        return SE3SearchResult(theta[0], float(ll[0]), theta[firsts], ll[firsts])


class SE3ModeMixture(PoseMixture):
    """Gaussian mixture in the tangent spaces of SE(3) modes plus a share of the prior.

    Parameters
    ----------
    means : array_like, shape (K, 6)
        The modes (translation, rotation vector).
    log_weights, prior_share
        As in :class:`~ergoloc.localization.mode_mixture.PoseMixture`.
    std : array_like, shape (2,)
        Translation and rotation standard deviations (> 0; rotation <= 0.5 rad).
    prior : SE3Prior
        The defensive component.
    """

    dim = 6
    second = "rotation"

    def __init__(self, means, log_weights, std, prior: SE3Prior, prior_share: float):
        super().__init__(means, log_weights, std, prior, prior_share)
        self._q = transform3.quaternion_from_rotvec(self.means[:, 3:])

    def _around(self, k: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Poses ``(n, 6)`` drawn from the components ``k``: steps in their tangent spaces."""
        delta = rng.normal(size=(k.size, 6)) * np.repeat(self.std, 3)
        return transform3.compose_right(self.means[k], delta)

    def log_density(self, theta) -> np.ndarray:
        """``log q(theta)``, shape (P,)."""
        th = np.asarray(theta, dtype=float)
        st, sr = self.std
        d2 = np.sum((th[:, None, :3] - self.means[None, :, :3]) ** 2, axis=2)
        log_t = -0.5 * d2 / st ** 2 - 1.5 * _LOG_2PI - 3.0 * math.log(st)
        rel = transform3.quaternion_multiply(transform3.quaternion_conjugate(self._q)[None],
                                             transform3.quaternion_from_rotvec(th[:, 3:])[:, None])
        a = np.linalg.norm(transform3.rotvec_from_quaternion(rel), axis=2)
        # log(a^2 / (2 (1 - cos a))), -> 0 at a = 0.
        haar = np.where(a > 1e-4, np.log(np.maximum(a * a, 1e-300))
                        - np.log(np.maximum(2.0 * (1.0 - np.cos(a)), 1e-300)), a * a / 12.0)
        log_r = -0.5 * (a / sr) ** 2 - 1.5 * _LOG_2PI - 3.0 * math.log(sr) + _LOG_8PI2 + haar
        return self._mix(th, log_t, log_r)
