"""Principal stresses (Eqs. 21–24) and the spherical/deviatoric split (Eq. 26)."""

import numpy as np
import pytest

from molstress.analysis import principal_stresses, split_stress


def random_symmetric(rng, n, dim):
    a = rng.normal(size=(n, dim, dim))
    return -(a @ np.swapaxes(a, 1, 2))   # negative semi-definite, like tau_mol


@pytest.mark.nojit
@pytest.mark.parametrize("dim", [2, 3])
def test_eigenpairs(rng, dim):
    tau = random_symmetric(rng, 500, dim)
    pr = principal_stresses(tau)
    ref = np.linalg.eigvalsh(tau)[:, ::-1]
    np.testing.assert_allclose(pr.values, ref, rtol=1e-12, atol=1e-12)
    assert np.all(np.diff(pr.values, axis=1) <= 0)
    # tau t_k = tau_k t_k, unit length, mutually orthogonal
    np.testing.assert_allclose(tau @ pr.directions, pr.directions * pr.values[:, None, :],
                               atol=1e-11)
    np.testing.assert_allclose(np.swapaxes(pr.directions, 1, 2) @ pr.directions,
                               np.broadcast_to(np.eye(dim), tau.shape), atol=1e-12)
    # Eq. (24): scaled directions have length |tau_k|
    np.testing.assert_allclose(np.linalg.norm(pr.scaled, axis=1), np.abs(pr.values), rtol=1e-12)


@pytest.mark.nojit
def test_closed_form_2d_equals_eigh_in_degenerate_cases():
    eps = 1e-14
    tau = np.array([
        [[-1.0, 0.0], [0.0, -3.0]],     # diagonal: tau_12 = 0 (Eq. 23 divides by it)
        [[-3.0, 0.0], [0.0, -1.0]],
        [[-2.0, 0.0], [0.0, -2.0]],     # isotropic
        [[-2.0, eps], [eps, -2.0]],
        [[0.0, 0.0], [0.0, 0.0]],
        [[-1.0, 1e-9], [1e-9, -1.0 - 1e-3]],
    ])
    pr = principal_stresses(tau)
    np.testing.assert_allclose(pr.values, np.linalg.eigvalsh(tau)[:, ::-1], atol=1e-15)
    np.testing.assert_allclose(tau @ pr.directions, pr.directions * pr.values[:, None, :],
                               atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(pr.directions, axis=1), 1.0, rtol=1e-14)
    # tau_I of diag(-1, -3) points along e1, of diag(-3, -1) along e2
    np.testing.assert_allclose(np.abs(pr.directions[0, :, 0]), [1, 0])
    np.testing.assert_allclose(np.abs(pr.directions[1, :, 0]), [0, 1])


@pytest.mark.nojit
def test_eq23_form(rng):
    """The 2D directions are parallel to Eq. (23): t = (1, -(tau_11 - tau_k)/tau_12)."""
    tau = random_symmetric(rng, 50, 2)
    pr = principal_stresses(tau)
    for k in range(2):
        t = np.stack([np.ones(50), -(tau[:, 0, 0] - pr.values[:, k]) / tau[:, 0, 1]], 1)
        t /= np.linalg.norm(t, axis=1)[:, None]
        np.testing.assert_allclose(np.abs(np.sum(t * pr.directions[:, :, k], axis=1)), 1.0,
                                   rtol=1e-10)


@pytest.mark.nojit
@pytest.mark.parametrize("dim", [1, 2, 3])
def test_split(rng, dim):
    tau = random_symmetric(rng, 20, dim)
    sp, dev = split_stress(tau)
    np.testing.assert_allclose(sp + dev, tau, atol=1e-14)
    np.testing.assert_allclose(np.trace(dev, axis1=1, axis2=2), 0.0, atol=1e-13)
    np.testing.assert_allclose(sp, np.trace(tau, axis1=1, axis2=2)[:, None, None] / dim
                               * np.eye(dim))


@pytest.mark.nojit
def test_bad_tensors():
    with pytest.raises(ValueError, match="symmetric"):
        principal_stresses(np.array([[1.0, 2.0], [0.0, 1.0]]))
    with pytest.raises(ValueError, match="shape"):
        principal_stresses(np.zeros((3, 2, 3)))
    with pytest.raises(ValueError, match="NaN"):
        split_stress(np.full((1, 2, 2), np.nan))
