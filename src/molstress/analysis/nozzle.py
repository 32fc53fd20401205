"""The nozzle example of Sec. III (Eqs. 14–15, App. B): molecular stress of a plug flow v1 = a x1².

Particles sit on a Cartesian lattice in a 2D channel, non-periodic along the flow (x1) and
periodic across it (x2), each carrying the exact velocity v1 = a x1², v2 = 0 (no noise). Along the
centre line we evaluate tau_mol,11 and ∂1 tau_mol,11 = (div tau_mol)_1 and compare them with the
continuum limit of the same kernel average (Σ -> ∫ at density rho_ref): with the kernel moments
σ² = ∫ s1² W and μ4 = ∫ s1⁴ W,

    U1 = a (x1² + σ²),   w1 = a (2 x1 s1 + s1² - σ²),
    tau_11 = -rho_ref a² (4 σ² x1² + μ4 - σ⁴),   ∂1 tau_11 = -8 rho_ref a² σ² x1.

Both are negative for x1 > 0: the molecular stress opposes the stretching of the kernel element
and, growing downstream, decelerates the flow (the paper's conclusion).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import kernels as _kernels
from ..core import validate
from ..core.box import Box
from .fields import kernel_fields

#: The stress scales [N/m] that float64 holds to its full precision: from its smallest normal
#: number over its epsilon (below, the sums of squared velocities lose digits) to its largest.
TINY = np.finfo(np.float64).tiny / np.finfo(np.float64).eps
HUGE = np.finfo(np.float64).max
#: The deviation of the discrete tau_mol,11 from its continuum curve beyond which the nozzle
#: example warns: Wendland C4 in 2D is 0.34 % off at the paper's N_NGB = 32, 4.9 % at 16 and
#: 58 % at 8, where the kernel sum over a handful of lattice sites is no longer the integral
#: that Eq. (15) evaluates.
DEVIATION_LIMIT = 0.05


@dataclass(frozen=True)
class NozzleResult:
    """Centre-line profiles: x1 (n,) m; tau11, dtau11 (discrete, from the particles);
    tau11_continuum, dtau11_continuum (continuum limit); H m; sigma2 m²; parameters."""

    x1: np.ndarray
    tau11: np.ndarray
    dtau11: np.ndarray
    tau11_continuum: np.ndarray
    dtau11_continuum: np.ndarray
    H: float
    sigma2: float
    a: float
    spacing: float
    n_ngb: float
    kernel: str

    @property
    def deviation(self) -> float:
        """The largest relative deviation of tau11 from tau11_continuum on the centre line."""
        return float(np.max(np.abs(self.tau11 / self.tau11_continuum - 1)))

    def conclusions(self) -> list[str]:
        """The paper's sign conclusions (Sec. III), checked on the discrete profiles."""
        neg = bool(np.all(self.tau11 < 0))
        down = self.x1 > 0
        dneg = bool(np.all(self.dtau11[down] < 0))
        return [
            f"tau_mol,11 < 0 everywhere on the centre line: {'yes' if neg else 'NO'} "
            "(Eq. 15: the stress vector tau n opposes the flow)",
            f"d1 tau_mol,11 < 0 downstream: {'yes' if dneg else 'NO'} "
            "(the stress grows downstream, so div tau_mol decelerates the flow, Eq. 9)",
            f"largest deviation of tau_mol,11 from the continuum curve: "
            f"{100 * self.deviation:.2f} %",
            "the molecular stress is driven by the curvature d2v1/dx1^2 = 2a of the velocity "
            f"field (App. B); here 2a = {2 * self.a:g} 1/(m s)",
        ]

    def warnings(self) -> list[str]:
        """A line when the discrete stress lies more than DEVIATION_LIMIT off the continuum
        curve: the kernel then spans too few lattice sites for its sums to approach the
        integrals of Eq. (15), so the comparison says little about the molecular stress."""
        dev = self.deviation
        if dev <= DEVIATION_LIMIT:
            return []
        return [f"nozzle: tau_mol,11 lies {100 * dev:.3g} % off its continuum curve "
                f"(more than {100 * DEVIATION_LIMIT:g} %): H = {self.H:.3g} m from N_NGB = "
                f"{self.n_ngb:g} spans too few lattice sites for the kernel sums to approach "
                f"the integrals of Eq. (15); give a larger --n-ngb"]


def nozzle_profile(a: float = 1.0, spacing: float = 0.01, length: float = 1.0,
                   n_ngb: float = 32.0, kernel: str = "wendland_c4",
                   rho_ref: float = 1000.0) -> NozzleResult:
    """tau_mol,11 and ∂1 tau_mol,11 along a channel [0, length] with v1 = a x1² (Eqs. 14–15).

    a [1/(m s)], spacing Δl [m], length [m], rho_ref [kg/m²]; H from N_NGB (2D). The profile is
    evaluated at the particles of the centre row whose support stays inside the channel.
    ValueError for an H not above Δl (each element holds its own particle alone), or an a or
    H that puts tau_11 beyond float64.
    """
    for name, val in (("a", a), ("spacing", spacing), ("length", length), ("rho_ref", rho_ref)):
        if not (np.isfinite(val) and val > 0):
            raise ValueError(f"nozzle: {name} must be finite and > 0, got {val!r}")
    k = _kernels.get(kernel)
    H = _kernels.support_radius(n_ngb, spacing, 2)
    counts = [length / spacing, max(8.0, float(np.ceil(2.5 * H / spacing)))]   # per axis
    validate.countable(f"nozzle: spacing {spacing:g} m along length {length:g} m", counts)
    n1, n2 = int(round(counts[0])), int(counts[1])
    if n1 * spacing < 4 * H:
        raise ValueError(f"nozzle: length {length} m is too short for H = {H:g} m")
    box = Box([n1 * spacing, n2 * spacing], periodic=[False, True])
    validate.support_fits(np.array([H]), box)     # kernel_fields's check, before ours below
    if H <= spacing:            # no other lattice site within r < H: tau is round-off alone
        raise ValueError(f"nozzle: H = {H:.3g} m from N_NGB = {n_ngb:g} is not larger than the "
                         f"spacing {spacing:g} m, so each kernel element holds its own particle "
                         f"alone")
    # tau_11 grows as a²: beyond float64's range (a = 1e200 overflowed, a = 1e-160 underflowed
    # to a "100 %" deviation) the comparison means nothing
    s2 = k.second_moment(H, 2)
    with np.errstate(over="ignore", under="ignore"):
        scale = rho_ref * np.float64(a) ** 2 * np.array([s2**2, s2 * length**2])
    if not (np.all(np.isfinite(scale)) and scale.min() > TINY and scale.max() < HUGE):
        raise ValueError(f"nozzle: a = {a:g} 1/(m s) and H = {H:.3g} m put tau_mol,11 (about "
                         f"rho_ref a² sigma² x1², Eq. 15) outside the range of float64")
    g1 = (np.arange(n1) + 0.5) * spacing
    g2 = (np.arange(n2) + 0.5) * spacing
    X1, X2 = np.meshgrid(g1, g2, indexing="ij")
    x = np.column_stack([X1.ravel(), X2.ravel()])
    v = np.column_stack([a * x[:, 0] ** 2, np.zeros(len(x))])
    m = rho_ref * spacing**2
    # Kernel centres on the particles of one lattice row, clear of the walls: between lattice
    # sites the discrete sums oscillate with the lattice period, and that oscillation's slope
    # is as large as the physical one.
    x1 = g1[(g1 >= H) & (g1 <= n1 * spacing - H)]
    pts = np.column_stack([x1, np.full(x1.size, g2[n2 // 2])])
    f = kernel_fields(x, v, m, H, box, kernel=k.name, points=pts)
    mu4 = k.fourth_moment(H, 2)
    return NozzleResult(
        x1=x1, tau11=f.tau[:, 0, 0], dtau11=f.div_tau[:, 0],
        tau11_continuum=-rho_ref * a**2 * (4 * s2 * x1**2 + mu4 - s2**2),
        dtau11_continuum=-8 * rho_ref * a**2 * s2 * x1,
        H=H, sigma2=s2, a=a, spacing=spacing, n_ngb=n_ngb, kernel=k.name)
