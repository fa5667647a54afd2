"""Kernels of the numpy reference (aerotether.reference.dcm,
aerotether.reference.forces.drag) against finite differences and quadrature.

DCM partials (Eqs. 8, 9, 16, 17, 32-34) against central differences of
T = C1 C2 C3; the rod-drag integrals I_n of Eq. (71) against adaptive
quadrature, including the horizontal rod (a = 0) where the closed forms
cancel and the series takes over.  (The Rust kernels have the same checks
inline: rust/geometry/dcm.rs, rust/equations/forces/drag.rs.)
"""

import numpy as np
import pytest
from scipy.integrate import quad

from aerotether.reference.dcm import Euler
from aerotether.reference.forces.drag import SERIES_SWITCH, rod_integrals


@pytest.mark.parametrize("k", [2, 3])
def test_dcm_partials_against_central_differences(k):
    rng = np.random.default_rng(k)
    ang = rng.uniform(-1.2, 1.2, k)
    rates = rng.uniform(-1, 1, k)
    eu = Euler(ang, rates)
    h = 1e-6
    for a in range(k):
        dp, dm = ang.copy(), ang.copy()
        dp[a] += h
        dm[a] -= h
        fd = (Euler(dp, rates).T - Euler(dm, rates).T) / (2 * h)
        np.testing.assert_allclose(eu.dT[a], fd, atol=1e-9)
        for b in range(k):
            fd2 = (Euler(dp, rates).dT[b] - Euler(dm, rates).dT[b]) / (2 * h)
            np.testing.assert_allclose(eu.d2T[a][b], fd2, atol=1e-8)
    # Ṫ (Eq. 8) and T̈ at α̈ = 0 (Eq. 16) along the path α(t) = α + α̇ t
    fd_dot = (Euler(ang + h * rates, rates).T - Euler(ang - h * rates, rates).T) / (2 * h)
    np.testing.assert_allclose(eu.Tdot, fd_dot, atol=1e-9)
    hh = 1e-4
    fd_ddot = (Euler(ang + hh * rates, rates).T - 2 * eu.T
               + Euler(ang - hh * rates, rates).T) / hh**2
    np.testing.assert_allclose(eu.Tddot0, fd_ddot, atol=1e-6)
    # T is a rotation
    np.testing.assert_allclose(eu.T @ eu.T.T, np.eye(3), atol=1e-15)


@pytest.mark.parametrize("z", [0.0, 1e-12, 1e-8, -1e-8, 0.3, -0.7, 0.999, 1.0, 1.001, -1.5,
                               3.0, 25.0, -8.0])
@pytest.mark.parametrize("y", [7016.0, 1.0])
def test_rod_integrals_against_quadrature(z, y):
    a = z / y
    got = rod_integrals(a, y)
    for n in range(3):
        expect, err = quad(lambda xi: xi**n * np.exp(-a * xi), 0.0, y, epsabs=0, epsrel=1e-13)
        assert got[n] == pytest.approx(expect, rel=3e-13), (n, z)  # quad reaches ~1e-13


def test_series_and_closed_form_agree_at_the_switch():
    y = 5000.0
    for z in (SERIES_SWITCH * (1 - 1e-12), -SERIES_SWITCH * (1 - 1e-12)):
        a = z / y
        s = rod_integrals(a, y)  # series side
        a2 = a * (1 + 2e-12)
        c = rod_integrals(a2, y)  # closed-form side
        np.testing.assert_allclose(s, c, rtol=1e-11)


def test_horizontal_rod_is_plain_moments():
    # a = 0: I_n = y^(n+1)/(n+1) exactly
    y = 1234.5
    np.testing.assert_allclose(rod_integrals(0.0, y), [y, y**2 / 2, y**3 / 3], rtol=1e-15)
