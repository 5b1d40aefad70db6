"""Localization of a moved environment (paper Sec. VI, Algorithm 3).

- :class:`ContactLikelihood`: p(y | theta, x) of a frozen model moved by g(theta).
- :class:`ParticleFilter`: SE(2) particle filter with resample-move and
  contact-set proposals (Bayes update, paper Eq. 9).
- :func:`expected_information_density` / :func:`expected_information_grid`:
  the expected information density of paper Lemma 1 (Eq. 5).

Recommended import::

    from ergoloc.localization import (
        ContactLikelihood, ParticleFilter, expected_information_density,
        expected_information_grid)
"""

from ergoloc.localization.eid import (
    expected_information_density,
    expected_information_grid,
    expected_information_matrix,
)
from ergoloc.localization.likelihood import ContactLikelihood
from ergoloc.localization.particle_filter import ParticleFilter

__all__ = [
    "ContactLikelihood",
    "ParticleFilter",
    "expected_information_density",
    "expected_information_grid",
    "expected_information_matrix",
]
