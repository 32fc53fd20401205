"""Case configuration: defaults (``schema``) -> case file (TOML) -> ``--set`` overrides.

Unknown sections or keys, wrong types and impossible values raise ``ValueError`` with a
did-you-mean, before anything is compiled.
"""

from __future__ import annotations

import json
import math
import os
import re
import tomllib
from dataclasses import fields, replace
from importlib import resources
from pathlib import Path

from .._errors import did_you_mean, unknown
from ..core import validate
from .schema import SECTIONS, Config

BUILTIN = ("kolmogorov", "kolmogorov-laminar", "kolmogorov-demo", "taylor-green")


def _builtin_text(name: str) -> str:
    case = resources.files("molstress.cases.builtin").joinpath(f"{name}.toml")
    return case.read_text(encoding="utf-8")


#: The magnitudes [SI units] a configuration's numbers may take, besides 0. Nothing in a fluid
#: is near them, and beyond them the squares and cubes the schemes form leave float64: a c_s of
#: 1e300 m/s was an OverflowError, a rho_ref of 5e-324 kg/m^dim a ZeroDivisionError.
MAGNITUDES = (1e-100, 1e100)


def _in_range(where: str, value: float) -> None:
    if value != 0 and not MAGNITUDES[0] <= abs(value) <= MAGNITUDES[1]:
        raise ValueError(f"{where} = {value!r} is beyond the magnitudes molstress takes "
                         f"({MAGNITUDES[0]:g} to {MAGNITUDES[1]:g} in SI units, or 0)")


def _coerce(section: str, key: str, value, default):
    where = f"{section}.{key}"
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ValueError(f"{where} must be true or false, not {value!r}")
        return value
    if isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"{where} must be an integer, not {value!r}")
        return value
    if isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{where} must be a number, not {value!r}")
        if not math.isfinite(value):
            raise ValueError(f"{where} must be finite, not {value!r}")
        _in_range(where, value)
        return float(value)
    if isinstance(default, str):
        if not isinstance(value, str):
            raise ValueError(f"{where} must be a string, not {value!r}")
        return value
    if isinstance(default, list):
        if not isinstance(value, list) or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            raise ValueError(f"{where} must be a list of numbers, not {value!r}")
        if not all(math.isfinite(v) for v in value):
            raise ValueError(f"{where} must be finite, not {value!r}")
        for k, v in enumerate(value):
            _in_range(f"{where}[{k}]", v)
        return [float(v) for v in value]
    raise TypeError(where)  # pragma: no cover - schema types are the ones above


def _merge(cfg: Config, tree: dict, origin: str) -> Config:
    for section, table in tree.items():
        if section == "case":
            if not isinstance(table, str):
                raise ValueError(f"{origin}: case must be a string")
            cfg = replace(cfg, case=table)
            continue
        if section not in SECTIONS:
            raise ValueError(f"{origin}: unknown section [{section}]"
                             f"{did_you_mean(section, SECTIONS)}")
        if not isinstance(table, dict):
            raise ValueError(f"{origin}: [{section}] must be a table")
        sec = getattr(cfg, section)
        known = {f.name: getattr(sec, f.name) for f in fields(sec)}
        changes = {}
        for key, value in table.items():
            if key not in known:
                raise ValueError(f"{origin}: unknown key {section}.{key}"
                                 f"{did_you_mean(key, known)}")
            changes[key] = _coerce(section, key, value, known[key])
        cfg = replace(cfg, **{section: replace(sec, **changes)})
    return cfg


def _parse_set(item: str) -> dict:
    """'section.key=value' (value in TOML syntax; bare words are strings) -> nested dict.

    A bare word is a string where TOML does not read it, and always for a key whose value is
    text: ``output.dir=2024-01-01`` names that directory, where TOML reads a date. A value that
    opens as a TOML string, array or table does (a quote, '[' or '{') must be one: '"run1' or
    '[1, 2' is a ValueError naming the key and TOML's reason, not a directory '"run1'."""
    if "=" not in item or "." not in item.split("=", 1)[0]:
        raise ValueError(f"--set expects section.key=value, got {item!r}")
    lhs, rhs = item.split("=", 1)
    section, key = (part.strip() for part in lhs.split(".", 1))
    rhs = rhs.strip()
    quoted = rhs[:1] in ("\"", "'", "[", "{")
    # the schema's classes hold its defaults: a str default makes a text key
    if not quoted and isinstance(getattr(SECTIONS.get(section), key, None), str):
        return {section: {key: rhs}}
    try:
        value = tomllib.loads(f"v = {rhs}")["v"]
    except tomllib.TOMLDecodeError as exc:
        if quoted:
            why = re.sub(r" \(at (line \d+, column \d+|end of document)\)$", "", str(exc))
            raise ValueError(f"--set {lhs.strip()}: {rhs!r} is not a TOML value ({why}); only "
                             f"a bare word is taken as a string") from None
        value = rhs
    return {section: {key: value}}


#: What ``run --resume`` may change, as GIZMO rereads TimeMax, TimeLimitCPU,
#: CpuTimeBetRestartFile and CourantFac on a restart: when the run ends, how often it
#: checkpoints by wall time, whether it shows progress, and its time step (the CFL and viscous
#: factors, or a fixed step), so that a run that blew up goes on from its last good checkpoint
#: with a smaller step. The rest would make the resumed run another run.
RESUMABLE = ("time.t_end", "output.checkpoint_wall", "output.progress", "time.cfl",
             "time.cfl_visc", "time.dt")


def resumable(overrides: list[str] | tuple[str, ...]) -> list[tuple[str, dict]]:
    """The parsed ``--set`` overrides of a resumed run; ValueError for any key not in
    RESUMABLE (checked before the checkpoint is read)."""
    trees = []
    for item in overrides:
        tree = _parse_set(item)
        (section, table), = tree.items()
        (key,) = table
        if f"{section}.{key}" not in RESUMABLE:
            raise ValueError(f"--set {item}: a resumed run keeps its configuration but "
                             f"{', '.join(RESUMABLE)}")
        trees.append((item, tree))
    return trees


def resumed(cfg: Config, overrides: list[str] | tuple[str, ...]) -> Config:
    """A checkpoint's configuration with the RESUMABLE ``--set`` overrides applied."""
    for item, tree in resumable(overrides):
        cfg = _merge(cfg, tree, f"--set {item}")
    return check(cfg, new=False)


def _case_text(path: Path) -> str:
    """The text of a case file: UTF-8, as TOML must be, less the byte-order mark that some
    editors (Windows Notepad's "UTF-8 with BOM") put first, which tomllib refuses."""
    data = path.read_bytes()
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        raise ValueError(f"{path}: not UTF-8 text, as TOML must be (line {line} holds the "
                         f"byte 0x{data[exc.start]:02x})") from None


def load(case: str | Path, overrides: list[str] | tuple[str, ...] = (),
         new: bool = True) -> Config:
    """Resolve a built-in case name or a TOML file, then apply ``--set`` overrides. new: the
    configuration of a run to start, whose initial.snapshot must exist (``check``); a run's
    own config.toml, read to describe it, need not find it any more."""
    case_s = str(case)
    if case_s in BUILTIN:
        text, origin = _builtin_text(case_s), f"built-in case {case_s}"
    else:
        path = Path(case_s)
        if path.suffix != ".toml" and not path.exists():
            raise ValueError(f"unknown case {case_s!r}{did_you_mean(case_s, BUILTIN)}; "
                             f"built-in cases: {', '.join(BUILTIN)}, or give a .toml file")
        if path.is_dir():
            raise ValueError(f"{path}: a directory, not a case file")
        if not path.is_file():
            raise ValueError(f"{path}: no such case file")
        text, origin = _case_text(path), str(path)
    try:
        tree = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{origin}: not valid TOML ({exc})") from None
    # a case file that does not name itself is named by its file, so that two of them do not
    # share a name or, through it, an output directory
    cfg = _merge(Config(case=case_s if case_s in BUILTIN else Path(case_s).stem), tree, origin)
    for item in overrides:
        cfg = _merge(cfg, _parse_set(item), f"--set {item}")
    if cfg.case in ("", ".", "..") or "/" in cfg.case or os.sep in cfg.case:
        # it names the default output directory runs/CASE, which must be a directory of its
        # own: "" or "." would be runs/ itself, "../x" a directory outside it
        raise ValueError(f"{origin}: case = {cfg.case!r} is not a name (the default output "
                         f"directory is runs/CASE; to write elsewhere, set output.dir)")
    if not cfg.output.dir:
        cfg = replace(cfg, output=replace(cfg.output, dir=f"runs/{cfg.case}"))
    if cfg.initial.snapshot:
        snap = cfg.initial.snapshot
        # a relative path is the working directory's, as GIZMO's InitCondFile and output.dir
        # are; one that only the case file's directory holds was most likely meant from there
        beside = Path(case_s).parent / snap
        if (new and case_s not in BUILTIN and not os.path.isabs(snap) and not Path(snap).exists()
                and beside.exists()):
            raise ValueError(f"initial.snapshot = {snap!r} is not in the working directory, "
                             f"{os.getcwd()}, which a relative path is taken from; the case "
                             f"file's directory holds one: give initial.snapshot = "
                             f"{toml_string(os.path.abspath(beside))}")
        # the run records where its particles came from wherever it is resumed or read from
        cfg = replace(cfg, initial=replace(cfg.initial, snapshot=os.path.abspath(snap)))
    return check(cfg, new)


def from_dict(tree: dict, origin: str = "configuration") -> Config:
    """A Config from ``Config.as_dict()`` output (e.g. stored in a checkpoint): a run's own,
    whose initial.snapshot, read when it started, need not exist now."""
    return check(_merge(Config(), tree, origin), new=False)


def check(cfg: Config, new: bool = True) -> Config:
    """Physical and numerical sanity of a resolved configuration (raises ValueError); new: of
    a run to start, so that its initial.snapshot must exist."""
    from .. import kernels

    texts = [("case", cfg.case)] + [(f"{name}.{f.name}", getattr(getattr(cfg, name), f.name))
                                    for name in SECTIONS for f in fields(getattr(cfg, name))]
    for where, value in texts:
        if isinstance(value, str):
            _utf8(where, value)
    d = cfg.domain
    if d.dim not in (1, 2, 3):
        raise ValueError(f"domain.dim must be 1, 2 or 3, not {d.dim}")
    if len(d.lengths) != d.dim:
        raise ValueError(f"domain.lengths needs {d.dim} entries, got {len(d.lengths)}")
    positive = [("domain.lengths", min(d.lengths)), ("lattice.spacing", cfg.lattice.spacing),
                ("fluid.rho_ref", cfg.fluid.rho_ref), ("fluid.c_s", cfg.fluid.c_s),
                ("kernel.n_ngb", cfg.kernel.n_ngb), ("time.t_end", cfg.time.t_end),
                ("time.cfl", cfg.time.cfl), ("time.cfl_visc", cfg.time.cfl_visc),
                ("output.checkpoint_interval", cfg.output.checkpoint_interval),
                ("output.timeseries_interval", cfg.output.timeseries_interval)]
    for name, value in positive:
        if not value > 0:
            raise ValueError(f"{name} must be > 0, got {value!r}")
    nonneg = [("fluid.nu", cfg.fluid.nu), ("forcing.mu", cfg.forcing.mu),
              ("lattice.jitter", cfg.lattice.jitter), ("time.dt", cfg.time.dt),
              ("scheme.skin", cfg.scheme.skin), ("scheme.delta", cfg.scheme.delta),
              ("scheme.edac_alpha", cfg.scheme.edac_alpha),
              ("scheme.sort_interval", cfg.scheme.sort_interval),
              ("lattice.seed", cfg.lattice.seed),
              ("fluid.p_ref", cfg.fluid.p_ref),
              ("output.snapshot_interval", cfg.output.snapshot_interval),
              ("output.checkpoint_wall", cfg.output.checkpoint_wall)]
    for name, value in nonneg:
        if value < 0:
            raise ValueError(f"{name} must be >= 0, got {value!r}")
    if cfg.lattice.jitter > 0.5:
        # beyond half a spacing a particle leaves its lattice cell and may land on another
        raise ValueError(f"lattice.jitter must be <= 0.5 (of Δl), got {cfg.lattice.jitter!r}")
    kernels.get(cfg.kernel.name)
    from ..cases.initial import VELOCITY_FIELDS
    from ..schemes import DENSITIES, LIMITERS, PRESSURES, SCHEMES, SMOOTHINGS, VISCOSITIES
    choices = [("scheme.name", cfg.scheme.name, SCHEMES),
               ("scheme.viscosity", cfg.scheme.viscosity, VISCOSITIES),
               ("scheme.slope_limiter", cfg.scheme.slope_limiter, LIMITERS),
               ("scheme.density", cfg.scheme.density, DENSITIES),
               ("scheme.pressure", cfg.scheme.pressure, PRESSURES),
               ("kernel.smoothing", cfg.kernel.smoothing, SMOOTHINGS),
               ("initial.velocity", cfg.initial.velocity, VELOCITY_FIELDS)]
    for name, value, options in choices:
        if value not in options:
            raise unknown(name, value, options)
    U, c_s = cfg.initial.amplitude, cfg.fluid.c_s
    # the velocity put on the lattice; a run from a snapshot takes the snapshot's
    velocity = None if cfg.initial.snapshot else cfg.initial.velocity
    if velocity not in (None, "rest") and abs(U) >= c_s:
        # the schemes assume a Mach number well below 1 (the Taylor–Green vortex's analytic
        # pressure, put into the density through the EOS, makes it negative from U = √2 c_s)
        raise ValueError(f"initial.amplitude = {U:g} m/s is not below fluid.c_s = {c_s:g} m/s "
                         f"(Mach {abs(U) / c_s:.3g}): a weakly compressible flow needs "
                         f"U << c_s (the taylor-green case: Mach 0.1)")
    if velocity == "taylor_green" and d.dim != 2:
        raise ValueError(f"initial.velocity = \"taylor_green\" is a 2D vortex; domain.dim "
                         f"is {d.dim}")
    if d.dim == 1:
        # both vary along x2, which a line has not: the forcing would be zero, and a
        # "Kolmogorov" velocity along x1 would be a sound wave, not a shear flow
        if cfg.forcing.chi != 0:
            raise ValueError(f"forcing.chi = {cfg.forcing.chi:g} m/s² needs domain.dim >= 2: "
                             f"the Kolmogorov forcing χ sin(k2 x2) e1 varies along x2 (set "
                             f"forcing.chi = 0 in 1D)")
        if velocity == "kolmogorov":
            raise ValueError("initial.velocity = \"kolmogorov\" (u1 = U sin(k2 x2)) needs "
                             "domain.dim >= 2")
    if cfg.scheme.transport_velocity and cfg.scheme.name != "wcsph":
        raise ValueError(f"scheme.transport_velocity is a WCSPH option; scheme "
                         f"{cfg.scheme.name!r} has none")
    if not 0 < cfg.scheme.low_mach <= 1:
        raise ValueError(f"scheme.low_mach must be in (0, 1], got {cfg.scheme.low_mach!r}")
    if cfg.scheme.low_mach != 1 and cfg.scheme.name != "mfm":
        raise ValueError(f"scheme.low_mach is an MFM option; scheme {cfg.scheme.name!r} has "
                         f"no Riemann solver")
    if cfg.scheme.density == "continuity" and (cfg.scheme.name != "wcsph"
                                               or cfg.scheme.transport_velocity):
        raise ValueError("scheme.density = \"continuity\" is for plain WCSPH (no "
                         "transport velocity)")
    if cfg.scheme.pressure == "edac" and not (cfg.scheme.name == "wcsph"
                                              and cfg.scheme.transport_velocity):
        raise ValueError("scheme.pressure = \"edac\" is for WCSPH with the transport velocity "
                         "(scheme.transport_velocity = true)")
    if cfg.scheme.delta > 0 and cfg.scheme.density != "continuity":
        raise ValueError("scheme.delta (δ-SPH) needs scheme.density = \"continuity\"")
    if cfg.scheme.transport_velocity and cfg.kernel.smoothing != "constant":
        raise ValueError("scheme.transport_velocity needs kernel.smoothing = \"constant\"")
    # a file, or the snapdir folder of a snapshot in several files
    if new and cfg.initial.snapshot and not Path(cfg.initial.snapshot).exists():
        raise ValueError(f"initial.snapshot: no such file {cfg.initial.snapshot!r} (a relative "
                         f"path is taken from the working directory)")
    counts = [L / cfg.lattice.spacing for L in d.lengths]
    validate.countable(f"lattice.spacing = {cfg.lattice.spacing:g} m in domain.lengths = "
                       f"{list(d.lengths)} m", counts)
    for a, (L, n) in enumerate(zip(d.lengths, counts)):
        if abs(n - round(n)) > 1e-6 * n:
            raise ValueError(f"domain.lengths[{a}] = {L} m is not a whole number of "
                             f"lattice.spacing = {cfg.lattice.spacing} m")
    H = kernels.support_radius(cfg.kernel.n_ngb, cfg.lattice.spacing, d.dim)
    if d.periodic and (1 + cfg.scheme.skin) * H > 0.5 * min(d.lengths):
        raise ValueError(f"H = {H:.4g} m (with skin {cfg.scheme.skin}) is larger than half the "
                         f"smallest box length {min(d.lengths):g} m")
    if not d.periodic:
        raise ValueError("domain.periodic = false needs walls, which no scheme has yet")
    return cfg


def unread(cfg: Config, base: Config | None = None) -> list[str]:
    """The settings given away from ``base`` that this configuration does not read, each with
    why (pyro2 and SWIFT report such keys): a value that does nothing is more likely a mistake
    than a wish. base: what the case gives before its ``--set`` overrides (a built-in case
    itself), by default the schema's defaults. Combinations that contradict each other are
    errors in ``check``."""
    d = Config() if base is None else base
    why: dict[str, str] = {}
    sc = cfg.scheme
    if sc.name == "mfm":
        why["scheme.viscosity"] = "MFM takes the viscous stress at its faces"
    else:
        why["scheme.slope_limiter"] = f"scheme {sc.name} has no slope limiter (MFM's)"
    if sc.pressure != "edac":
        why["scheme.edac_alpha"] = "it is EDAC's, and scheme.pressure is not \"edac\""
    if cfg.initial.snapshot:
        for key in ("lattice.jitter", "lattice.seed", "initial.velocity", "initial.amplitude"):
            why[key] = "the particles and velocities come from initial.snapshot"
    elif cfg.initial.velocity == "rest":
        why["initial.amplitude"] = "initial.velocity is \"rest\""
    if cfg.lattice.jitter == 0:
        why.setdefault("lattice.seed", "lattice.jitter is 0")
    if cfg.fluid.nu == 0:
        why["time.cfl_visc"] = "fluid.nu is 0, so there is no viscous limit of the step"
    if cfg.forcing.chi == 0 and (cfg.initial.snapshot or cfg.initial.velocity != "kolmogorov"):
        why["forcing.k2"] = ("forcing.chi is 0 and the initial velocity is not the Kolmogorov "
                             "mode, the two that take k2")
    if cfg.time.dt > 0:
        for key in ("time.cfl", "time.cfl_visc"):
            why[key] = "time.dt fixes the step"
    found = []
    for key, reason in why.items():
        section, name = key.split(".")
        value = getattr(getattr(cfg, section), name)
        if value != getattr(getattr(d, section), name):
            found.append(f"{key} = {value!r} is not read: {reason}")
    return found


def toml_string(text: str) -> str:
    """``text`` as a TOML basic string: quoted, with backslashes, quotes and control characters
    escaped (JSON's escapes are TOML's), so that a path such as ``C:\\runs`` survives. JSON
    leaves DEL (U+007F) as it is, which TOML forbids in a string."""
    return json.dumps(text, ensure_ascii=False).replace("\x7f", "\\u007f")


def set_option(key: str, text: str) -> str:
    """The ``--set`` item ``key=text`` that gives back the string ``text``: bare where
    ``_parse_set`` reads it as that string (``initial.snapshot=runs/a/snapshot_002.hdf5``),
    else TOML-quoted (a path that opens with a quote or ``[``, as ``[old]/s.hdf5``, or with
    space at either end)."""
    section, name = key.split(".", 1)
    try:
        if _parse_set(f"{key}={text}") == {section: {name: text}}:
            return f"{key}={text}"
    except ValueError:
        pass
    return f"{key}={toml_string(text)}"


def _utf8(where: str, text: str) -> None:
    """ValueError where ``text`` holds what UTF-8 cannot encode: a byte of a command-line
    argument or a file's name that was not UTF-8, which Python keeps as a lone surrogate
    (U+DC80 to U+DCFF). A run keeps its configuration as TOML, which is UTF-8 and cannot
    hold it, so such a run could not write its config.toml."""
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        try:
            shown = repr(os.fsencode(text))          # the bytes as they were: b'caf\xe9'
        except UnicodeEncodeError:                   # a surrogate not made of a byte
            shown = ascii(text)
        fix = "give the case file a UTF-8 name or a case key" if where == "case" else \
            "give it a UTF-8 name"
        raise ValueError(f"{where} = {shown} is not UTF-8 text (a byte of the "
                         f"command line or of a file's name that is not UTF-8): a run keeps "
                         f"its configuration in TOML, which is UTF-8; {fix}") from None


def format_config(cfg: Config) -> str:
    """The resolved configuration as commented TOML (what ``molstress check`` prints)."""
    lines = [f"case = {toml_string(cfg.case)}"]
    for name in SECTIONS:
        sec = getattr(cfg, name)
        lines += ["", f"[{name}]"]
        for f in fields(sec):
            v = getattr(sec, f.name)
            if isinstance(v, bool):
                text = "true" if v else "false"
            elif isinstance(v, str):
                text = toml_string(v)
            elif isinstance(v, list):
                text = "[" + ", ".join(repr(x) for x in v) + "]"
            else:
                text = repr(v)
            lines.append(f"{f.name} = {text} ".ljust(40) + f"# {f.metadata['doc']}")
    return "\n".join(lines)


__all__ = ["BUILTIN", "Config", "check", "format_config", "from_dict", "load", "set_option",
           "toml_string", "unread"]
