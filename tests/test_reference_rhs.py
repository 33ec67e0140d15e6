"""The reference's compiled right-hand side (issue 29): the laws' array forms, bit for bit.

`reference.compiled_rhs` calls one compiled function per evaluation instead of a
law at a time through numba's dispatcher; its states must not move by a bit.
"""

from __future__ import annotations

import numpy as np
import pytest

from hillmt_mj.params import Params
from hillmt_mj.sim import reference

_REFERENCE_CONDITIONS = [
    {},
    {"mass_kg": 0.3e-3, "beta_kg_per_m": 2.5e-4, "ema": 0.1},
    {"shortening_deactivation": True},
    {"force_length": True},
    {"force_length": True, "shortening_deactivation": True},
    {"dynamic_ema": True},
]


@pytest.mark.parametrize("changes", _REFERENCE_CONDITIONS)
def test_compiled_reference_rhs_is_the_laws_array_forms_bit_for_bit(changes):
    """The reference's one compiled right-hand side (issue 29) gives the laws' array forms' bits."""
    p = Params(**changes)
    rng = np.random.default_rng(29)
    scales = np.array([0.5, 1e-3, 1e-2, 0.3, 1e-3])[: reference.n_states(p)]
    f = reference.compiled_rhs(p)
    for i in range(500):
        y = rng.standard_normal(scales.size) * scales
        y[0] = abs(y[0]) if i % 3 else 0.0  # at rest too: the CE's 0/0 at act = 0
        for u in (0.0, 1.0):
            expected = reference._rhs_on_arrays(y, p, u)
            assert np.array_equal(f(0.0, y, p, u), expected, equal_nan=True)
            assert np.array_equal(reference.rhs(0.0, y, p, u), expected, equal_nan=True)
    columns = np.stack([rng.standard_normal(scales.size) * scales for _ in range(3)], axis=1)
    columns[0] = np.abs(columns[0])
    by_column = np.stack([f(0.0, columns[:, j].copy(), p, 1.0) for j in range(3)], axis=1)
    assert np.array_equal(reference.rhs(0.0, columns, p, 1.0), by_column)  # states by n: the array path
