"""Point terms of the run loop: the forcing and drag of Eq. (16)."""

import numpy as np
import pytest

from molstress.core.box import pad3
from molstress.physics.forcing import add_body_acceleration, forcing


@pytest.mark.nojit
@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("mu", [0.0, 0.7])
def test_body_acceleration_is_eq_16(dim, mu):
    """a += χ sin(k2 x2) e1 - μ v, added to what is there; no forcing in 1D."""
    rng = np.random.default_rng(dim)
    x, v, a = rng.uniform(0, 0.042, (50, dim)), rng.normal(size=(50, dim)), rng.normal(size=(50, 3))
    chi, k2 = 1.75, 1047.2
    a3 = a.copy()
    add_body_acceleration(pad3(x), pad3(v), a3, chi, k2, mu, dim)
    want = a.copy()
    want[:, :dim] += forcing(x, chi, k2) - mu * v
    np.testing.assert_allclose(a3, want, rtol=1e-14, atol=1e-15)
    if dim >= 2:
        np.testing.assert_allclose(forcing(x, chi, k2)[:, 0], chi * np.sin(k2 * x[:, 1]))
    else:
        assert np.all(forcing(x, chi, k2) == 0)
