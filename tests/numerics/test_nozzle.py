"""The nozzle example (Sec. III, Eqs. 14–15)."""

import numpy as np
import pytest

from molstress.analysis.nozzle import nozzle_profile


@pytest.fixture(scope="module")
def nozzle():
    return nozzle_profile(a=1.0, spacing=0.01)


def test_signs_of_the_paper(nozzle):
    assert np.all(nozzle.tau11 < 0)                       # Eq. (15)
    assert np.all(nozzle.x1 > 0)
    assert np.all(nozzle.dtau11 < 0)                      # grows downstream
    assert all("NO" not in line for line in nozzle.conclusions())


def test_matches_the_continuum_curve(nozzle):
    assert np.max(np.abs(nozzle.tau11 / nozzle.tau11_continuum - 1)) < 0.006
    assert np.max(np.abs(nozzle.dtau11 / nozzle.dtau11_continuum - 1)) < 0.03
    # the curve is quadratic in x1 with curvature -8 rho a² σ² (App. B: driven by d²v1/dx1²)
    c = np.polyfit(nozzle.x1, nozzle.tau11, 2)
    assert c[0] == pytest.approx(-4 * 1000.0 * nozzle.sigma2, rel=0.01)


def test_stress_scales_with_a_squared():
    r1 = nozzle_profile(a=1.0, spacing=0.02)
    r2 = nozzle_profile(a=3.0, spacing=0.02)
    np.testing.assert_allclose(r2.tau11, 9 * r1.tau11, rtol=1e-12)


@pytest.mark.nojit
def test_bad_parameters():
    with pytest.raises(ValueError, match="spacing"):
        nozzle_profile(spacing=-1.0)
    with pytest.raises(ValueError, match="too short"):
        nozzle_profile(spacing=0.1, length=0.5)


def test_the_deviation_falls_with_n_ngb_and_warns_above_its_limit():
    """The kernel sums approach the integrals of Eq. (15) as the kernel spans more lattice
    sites; the deviation is set by N_NGB (H/Δl), hardly by the spacing (the channel's length in
    spacings moves its fourth digit), and a result beyond DEVIATION_LIMIT says so."""
    from molstress.analysis.nozzle import DEVIATION_LIMIT

    devs = [nozzle_profile(spacing=0.02, n_ngb=n).deviation for n in (8, 12, 16, 20, 32)]
    assert all(a > b for a, b in zip(devs, devs[1:]))
    assert devs[0] > 10 * DEVIATION_LIMIT and devs[-1] < DEVIATION_LIMIT / 10
    assert nozzle_profile(spacing=0.01, n_ngb=8).deviation == pytest.approx(devs[0], rel=1e-3)
    assert len(nozzle_profile(spacing=0.02, n_ngb=8).warnings()) == 1
    assert nozzle_profile(spacing=0.02, n_ngb=32).warnings() == []
