"""A test oracle, not a test: the paper's equations stated again, independently of `hillmt_mj`.

Richards & Sawicki (2012), section 2.1, written from the paper's text alone
and importing nothing from the package, so that a test comparing the package
with it compares two independent readings of the same equations. pytest
collects nothing here; tests/test_laws.py and tests/test_traces.py use it.

Speeds are CE shortening speeds over V_max (positive when shortening), as in
the paper's Eq. 8.
"""

from scipy.optimize import brentq

#: The lengthening speed, in V_max, that the package caps the inverse at (docs/model.md).
CAP = 10.0


def fv(x):
    """Eq. 8a (x >= 0) and Eq. 8b (x < 0): the CE force over F_max act."""
    if x >= 0.0:
        return (1.0 - x) / (1.0 + x / 0.25)
    return 1.8 - 0.8 * (1.0 + x) / (1.0 - 7.56 * x / 0.25)


def inverse_fv(f):
    """The speed x with fv(x) = f, by bisection; -CAP past Eq. 8b's value there."""
    if f <= fv(-CAP):
        return brentq(lambda x: fv(x) - f, -CAP, 1.0, xtol=1e-15, rtol=1e-14)
    return -CAP


def ce_shortening_speed(force_N, act, *, f_max_N, v_max_m_per_s):
    """Eq. 6 solved for the CE shortening velocity (m/s); rest at 0/0, yield at no activation."""
    if act == 0.0:
        return 0.0 if force_N == 0.0 else -CAP * v_max_m_per_s
    return v_max_m_per_s * inverse_fv(force_N / (f_max_N * act))
