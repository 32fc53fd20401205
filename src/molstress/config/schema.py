"""The one source of defaults: typed, frozen sections with a doc string (and unit) per field.

Defaults are Table I of Okraschevski et al. (2021): the forced Kolmogorov flow at Δl = 125 µm.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields


def F(default, doc: str):
    """A config field: its default and the one-line description ``molstress check`` prints."""
    if isinstance(default, list):
        return field(default_factory=lambda: list(default), metadata={"doc": doc})
    return field(default=default, metadata={"doc": doc})


@dataclass(frozen=True)
class Domain:
    dim: int = F(2, "number of dimensions (1, 2 or 3)")
    lengths: list = F([0.042, 0.042], "box side lengths L_a [m] (Table I: L = 0.042 m)")
    periodic: bool = F(True, "periodic on every axis")


@dataclass(frozen=True)
class Lattice:
    spacing: float = F(125e-6, "initial Cartesian lattice spacing Δl [m] (Table I: 125 µm)")
    jitter: float = F(0.0, "random displacement of each particle, in units of Δl per axis "
                           "(at most 0.5)")
    seed: int = F(0, "seed of the jitter")


@dataclass(frozen=True)
class Initial:
    velocity: str = F("rest", "initial velocity: rest | taylor_green | kolmogorov")
    amplitude: float = F(0.0, "amplitude U of the initial velocity field [m/s]")
    snapshot: str = F("", "snapshot to start from: GIZMO-format file or snapdir folder, or PySPH "
                          "output (read in this box), relative to the working directory; "
                          "replaces the lattice and velocity above, and the run starts at its "
                          "time")


@dataclass(frozen=True)
class Fluid:
    rho_ref: float = F(1000.0, "reference density ρ_ref [kg/m^dim] (Eq. 17)")
    p_ref: float = F(400.0, "background pressure p_ref [Pa] (Eq. 17)")
    c_s: float = F(2.0, "artificial speed of sound c_s [m/s] (Eq. 17)")
    nu: float = F(1.6e-6, "kinematic viscosity ν [m²/s]")


@dataclass(frozen=True)
class Forcing:
    chi: float = F(1.75, "forcing amplitude χ [m/s²]: f = χ sin(k2 x2) e1 (Eq. 16)")
    k2: float = F(1047.2, "forcing wavenumber k2 [1/m] (Eq. 16)")
    mu: float = F(0.7, "Rayleigh drag coefficient μ [1/s]: f = -μ v (Eq. 16)")


@dataclass(frozen=True)
class Kernel:
    name: str = F("wendland_c4", "smoothing kernel (molstress kernels lists them)")
    n_ngb: float = F(32.0, "effective neighbour number N_NGB = C_d H^d n")
    smoothing: str = F("constant", "support radius H: constant (from N_NGB and Δl, the paper's "
                                   "WCSPH) | adaptive (per particle from N_NGB, as GIZMO)")


@dataclass(frozen=True)
class Scheme:
    name: str = F("wcsph", "discretisation scheme: wcsph | mfm (meshless finite mass, GIZMO)")
    viscosity: str = F("morris", "WCSPH laminar viscosity: morris (Morris 1997) | mcg "
                                 "(Monaghan–Cleary–Gingold); MFM uses the face stress")
    transport_velocity: bool = F(False, "transport-velocity formulation (Adami, Hu & Adams "
                                        "2013): p_ref acts only on the particle transport")
    density: str = F("summation", "WCSPH density: summation (Eq. 1/2) | continuity "
                                  "(dρ/dt = Σ m_j v_ij·∇W, integrated in time)")
    pressure: str = F("eos", "WCSPH pressure: eos (the Cole EOS of the density, Eq. 17) | edac "
                             "(entropically damped artificial compressibility, Ramachandran & "
                             "Puri 2019: p integrated in time from dp/dt = -ρ c_s² ∇·v + ν_e "
                             "∇²p, the neighbours' mean pressure taken out of the force as Basa, "
                             "Quinlan & Lastiwka 2009; needs transport_velocity)")
    edac_alpha: float = F(0.5, "EDAC pressure diffusion ν_e = α c_s h / 8, h = H/2 "
                               "(Ramachandran & Puri 2019 use α = 0.5)")
    delta: float = F(0.0, "δ-SPH density diffusion δ (Molteni & Colagrossi 2009; 0.1 is usual; "
                          "needs density = continuity); 0: off")
    slope_limiter: str = F("standard", "MFM slope limiters, GIZMO's SLOPE_LIMITER_TOLERANCE: "
                                       "conservative (0) | standard (1, GIZMO's default) | "
                                       "aggressive (2, the GIZMO paper's; for smooth flows)")
    low_mach: float = F(1.0, "MFM low-Mach correction (Thornber et al. 2008; not in GIZMO): "
                             "each Riemann problem's velocity jump is scaled by M in (0, 1], "
                             "so its dissipation ρ c_s Δu/2 becomes ρ M c_s Δu/2; 1: none "
                             "(GIZMO's HLLC); a flow built with c_s = 10 U takes M = 0.1")
    skin: float = F(0.15, "neighbour-list skin as a fraction of H (lists are reused while no "
                          "pair can have crossed it: particles that move alike, as in a smooth "
                          "flow, use it up slower than the fastest particle)")
    sort_interval: int = F(200, "steps between re-sortings of the particles into cell order, "
                                "which keeps neighbours near each other in memory once the "
                                "flow has mixed them (IDs go with the particles); 0: never")


@dataclass(frozen=True)
class Time:
    t_end: float = F(8.4, "simulated time T_sim [s] (Table I: 8.4 s)")
    cfl: float = F(0.1, "CFL factor C: Δt = C H / (c_s + max|v|) (WCSPH), "
                        "C min H / (v_sig / 2) (MFM)")
    cfl_visc: float = F(0.05, "viscous factor C_ν: Δt <= C_ν H² / ν")
    dt: float = F(0.0, "fixed time step [s]; 0 selects the CFL and viscous limits")


@dataclass(frozen=True)
class Output:
    dir: str = F("", "output directory (relative to the working directory); empty: runs/CASE, "
                     "CASE the case's name")
    snapshot_interval: float = F(0.1, "simulated time between GIZMO-format snapshots [s], "
                                            "and one at t_end (as GIZMO); 0: none")
    checkpoint_interval: float = F(0.5, "simulated time between checkpoints [s]")
    checkpoint_wall: float = F(3600.0, "wall-clock time between checkpoints besides those [s] "
                                       "(GIZMO's CpuTimeBetRestartFile): a run killed without "
                                       "warning loses at most this much work; 0: none")
    timeseries_interval: float = F(0.005, "simulated time between time-series rows [s]")
    progress: bool = F(True, "show a progress bar on a terminal (plain lines otherwise)")


SECTIONS = {"domain": Domain, "lattice": Lattice, "initial": Initial, "fluid": Fluid,
            "forcing": Forcing, "kernel": Kernel, "scheme": Scheme, "time": Time,
            "output": Output}


@dataclass(frozen=True)
class Config:
    domain: Domain = field(default_factory=Domain)
    lattice: Lattice = field(default_factory=Lattice)
    initial: Initial = field(default_factory=Initial)
    fluid: Fluid = field(default_factory=Fluid)
    forcing: Forcing = field(default_factory=Forcing)
    kernel: Kernel = field(default_factory=Kernel)
    scheme: Scheme = field(default_factory=Scheme)
    time: Time = field(default_factory=Time)
    output: Output = field(default_factory=Output)
    case: str = "default"   # the case's name: a built-in case's, or a case file's (its stem)

    def as_dict(self) -> dict:
        out = {"case": self.case}
        for name in SECTIONS:
            sec = getattr(self, name)
            out[name] = {f.name: getattr(sec, f.name) for f in fields(sec)}
        return out
