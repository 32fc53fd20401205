"""Command line: ``molstress {run,check,info,report,analyze,vtk,nozzle,demo,kernels}``
(thin: parse, call, exit code)."""

from __future__ import annotations

import argparse
import codecs
import math
import os
import signal
import sys

from ._errors import describe

EXIT_USAGE = 2
EXIT_ERROR = 1
EXIT_PIPE = 128 + signal.SIGPIPE
#: what analyze and vtk take
SNAPSHOTS = ("snapshot files or snapdir folders (GIZMO format, or PySPH's output), or run "
             "directories (their snapshot_NNN.hdf5, GIZMO's under its SnapshotFileBase and its "
             "snapdir_NNN folders, or PySPH's dumps)")
#: what run and check take with --set
SET_HELP = ("override one configuration value (repeatable); VALUE as in TOML (2e-3, "
            "[0.042, 0.042], \"my run\"), a bare word being a string")


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr (no usage dump)."""

    def error(self, message):
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="molstress", description="Implicit molecular stresses of kernel-based "
                "fluid elements (Okraschevski et al., PRE 103, 033304, 2021).")
    from . import __version__
    from .config import RESUMABLE

    p.add_argument("--version", action="version", version=f"molstress {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    a = sub.add_parser("analyze", help="kernel-element analysis of GIZMO-format snapshots "
                       "or of PySPH's output")
    a.add_argument("snapshots", nargs="+", metavar="SNAPSHOT", help=SNAPSHOTS)
    _pysph_options(a)
    a.add_argument("--out", default=None,
                   help="output directory (default: SNAPSHOT stem + _analysis beside it); with "
                        "several snapshots, OUT/STEM for each")
    g = a.add_mutually_exclusive_group()
    g.add_argument("--n-ngb", type=float, default=None,
                   help="constant H from this N_NGB and the mean spacing (default: the "
                        "snapshot's, from its header, else 32)")
    g.add_argument("--H", default=None,
                   help="constant support radius H in m, 'snapshot' for the file's SmoothingLength"
                        " or 'adaptive' for H per particle from the snapshot's N_NGB (GIZMO's "
                        "rule)")
    a.add_argument("--kernel", default=None,
                   help="default: the snapshot's, from its header, else wendland_c4")
    a.add_argument("--no-figures", action="store_true",
                   help="no molecular_stress.png (fields.hdf5 alone)")
    a.add_argument("--vtk", action="store_true",
                   help="also write fields.vtu, the same fields for ParaView")

    v = sub.add_parser("vtk", help="snapshots as VTK .vtu files and a .pvd time series for "
                       "ParaView")
    v.add_argument("snapshots", nargs="+", metavar="SNAPSHOT", help=SNAPSHOTS)
    _pysph_options(v)
    v.add_argument("--out", default=None,
                   help="output directory (default: vtk/ in the run directory or beside the "
                        "first snapshot)")

    n = sub.add_parser("nozzle", help="the nozzle example of Sec. III (v1 = a x1^2)")
    n.add_argument("--out", default="nozzle-output")
    n.add_argument("--a", type=float, default=1.0, help="v1 = a x1^2, a in 1/(m s)")
    n.add_argument("--spacing", type=float, default=0.01, help="lattice spacing in m")
    n.add_argument("--n-ngb", type=float, default=32.0)
    n.add_argument("--kernel", default="wendland_c4")

    d = sub.add_parser("demo", help="nozzle example, a reduced turbulent Kolmogorov run and its "
                       "report")
    d.add_argument("--out", default="demo-output")

    rp = sub.add_parser("report", help="paper-style report of a run directory (HTML + JSON)")
    rp.add_argument("run_dir")
    rp.add_argument("--out", default=None, help="output directory (default RUN_DIR/report)")
    rp.add_argument("--interval", type=float, nargs=2, default=(3.0, 8.4), metavar=("T0", "T1"),
                    help="averaging interval I_T in s (default 3 8.4, clipped to the run)")
    rp.add_argument("--t-star", type=float, default=4.1, help="time of the snapshot figures")

    r = sub.add_parser("run", help="run a built-in case (kolmogorov, kolmogorov-laminar, "
                       "taylor-green) or a case file")
    r.add_argument("case", nargs="?", help="built-in case name or CASE.toml")
    r.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help=SET_HELP)
    r.add_argument("--out", default=None, help="output directory (default: output.dir)")
    r.add_argument("--resume", metavar="DIR", default=None,
                   help="continue the run in DIR from its checkpoint (--set may change "
                        f"{', '.join(RESUMABLE)})")
    r.add_argument("--overwrite", action="store_true",
                   help="replace the run already in the output directory (its snapshots, "
                        "time series and checkpoint)")
    r.add_argument("--quiet", action="store_true", help="no progress output")

    c = sub.add_parser("check", help="print the resolved configuration of a case")
    c.add_argument("case")
    c.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help=SET_HELP)

    i = sub.add_parser("info", help="how far a run is (a run directory), or what a snapshot "
                       "or an analysis (analyze's fields.hdf5) holds")
    i.add_argument("paths", nargs="+", metavar="RUN_DIR|SNAPSHOT|FIELDS")
    _pysph_options(i)

    sub.add_parser("kernels", help="list the registered kernels")
    return p


def _pysph_options(p: argparse.ArgumentParser) -> None:
    """--domain, --open and --array: what reading PySPH's output needs (``read_snapshot``)."""
    p.add_argument("--domain", type=float, nargs="+", default=None,
                   metavar="BOUND", help="the box of PySPH output, which does not record it, or "
                   "of GIZMO's, whose header keeps BoxSize but not BOX_LONG_X/Y/Z: XMIN XMAX "
                   "[YMIN YMAX [ZMIN ZMAX]], periodic unless --open")
    p.add_argument("--open", action="store_true",
                   help="not periodic (GIZMO's header does not say; PySPH's needs --domain)")
    p.add_argument("--array", default=None,
                   help="PySPH output only: the particle array (default: the only one, or fluid)")


def _pysph_reading(args) -> dict:
    """``read_snapshot``'s domain, array and periodic from _pysph_options' arguments."""
    if args.domain is not None and len(args.domain) not in (2, 4, 6):
        raise ValueError(f"--domain takes 2, 4 or 6 numbers (min max per axis), got "
                         f"{len(args.domain)}")
    if args.open and args.domain is None:
        raise ValueError("--open goes with --domain, the box it leaves open")
    domain = None if args.domain is None else list(zip(args.domain[::2], args.domain[1::2],
                                                          strict=True))
    return {"domain": domain, "array": args.array, "periodic": False if args.open else None}


def _analysis_dirs(snapshots: list[str], out: str | None) -> list[str]:
    """The output directory of each snapshot's analysis: OUT for one (default STEM_analysis
    beside it), OUT/STEM for each of several; ValueError, before any is analysed, where two
    would share one."""
    from pathlib import Path

    if len(snapshots) == 1 and out is not None:
        return [out]
    dirs = [str(Path(out) / Path(s).stem) if out is not None else
            str(Path(s).with_suffix("")) + "_analysis" for s in snapshots]
    twice = [d for d in dirs if dirs.count(d) > 1]
    if twice:
        raise ValueError(f"two snapshots would both be analysed into {twice[0]}: give them one "
                         f"at a time, each with its --out")
    return dirs


def _run(args) -> None:
    from pathlib import Path

    from . import commands, kernels

    if args.command == "analyze":
        reading = _pysph_reading(args)
        snapshots = [str(p) for p in commands.snapshot_inputs(args.snapshots)]
        several = len(snapshots) > 1
        for snapshot, out in zip(snapshots, _analysis_dirs(snapshots, args.out), strict=True):
            res = commands.analyze(snapshot, out, n_ngb=args.n_ngb, H=args.H,
                                   kernel=args.kernel, figures=not args.no_figures,
                                   vtk=args.vtk, **reading)
            _warn(res.warnings)
            for line in [f"{snapshot}:"] * several + res.summary:
                print(line)
            print(f"fields: {res.fields_path}")
            if res.vtu_path is not None:
                print(f"fields: {res.vtu_path}")
            for p in res.figure_paths:
                print(f"figure: {p}")
    elif args.command == "vtk":
        written = commands.to_vtk(args.snapshots, args.out, **_pysph_reading(args))
        print(f"{len(written) - 1} snapshot(s) as .vtu in {written[-1].parent}; "
              f"time series: {written[-1]}")
    elif args.command == "info":
        # as ls: each path that cannot be described, and each damaged file of a run, is an
        # error line, the rest is described, and then the status is 1
        reading = _pysph_reading(args)
        faults = []
        for path in args.paths:
            try:
                lines, found = commands.info(path, **reading)
            except (ValueError, OSError) as exc:
                lines, found = [], [describe(exc)]
            for line in lines:
                print(line)
            sys.stdout.flush()           # before the error lines, where both go to a terminal
            for fault in found:
                _tell(f"molstress: error: {fault}")
            faults += found
        if faults:
            raise _Told
    elif args.command == "nozzle":
        res, fig = commands.nozzle(args.out, a=args.a, spacing=args.spacing, n_ngb=args.n_ngb,
                                   kernel=args.kernel)
        _warn(res.warnings())
        for line in res.conclusions():
            print(line)
        print(f"figure: {fig}")
    elif args.command == "demo":
        for line in commands.demo(args.out):
            print(line, flush=True)            # before the next part's progress on stderr
    elif args.command == "report":
        from .report import build_report

        out = args.out or str(Path(args.run_dir) / "report")
        summary = build_report(args.run_dir, out, interval=tuple(args.interval),
                               t_star=args.t_star)
        if "not_reached" in summary:
            print(summary["not_reached"])
        elif summary["reached_interval"]:
            print(f"u_rms = {summary['u_rms']:.4g} m/s, Omega = {summary['enstrophy']:.4g} 1/s^2 "
                  f"over [{summary['interval'][0]:.3g}, {summary['interval'][1]:.3g}] s")
        if "taylor_green" in summary:
            tg = summary["taylor_green"]
            print(f"taylor-green decay at t = {tg['t'][-1]:.4g} s: max|v| "
                  f"{100 * tg['max_v'][-1]:+.2f} %, projected {100 * tg['projected'][-1]:+.2f} %, "
                  f"max|U| {100 * tg['kernel'][-1]:+.2f} % (largest max|v| error "
                  f"{100 * tg['largest_max_v']['error']:+.2f} % at t = "
                  f"{tg['largest_max_v']['t']:.3g} s)")
        if not math.isclose(summary["t_star"], args.t_star, rel_tol=1e-9, abs_tol=1e-12):
            # --t-star past the run's end (or between snapshots) is taken at the nearest one
            print(f"snapshot figures at t = {summary['t_star']:.4g} s, the snapshot nearest "
                  f"t* = {args.t_star:g} s")
        print(f"report: {Path(out) / 'index.html'}")
    elif args.command == "check":
        from . import config

        cfg = config.load(args.case, args.set)
        print(config.format_config(cfg))
        _warn(_unread(args.case, cfg))
    elif args.command == "run":
        _run_case(args)
    elif args.command == "kernels":
        for name in kernels.names():
            print(f"{name:16s} {kernels.get(name).reference}")


def _unread(case: str, cfg) -> list[str]:
    """config.unread of what the --set overrides give a built-in case, or of a case file."""
    from . import config

    return config.unread(cfg, config.load(case) if case in config.BUILTIN else None)


def _warn(lines) -> None:
    """Warnings, a line each on stderr: settings the configuration does not read
    (config.unread), advice a run found as it was set up (Simulation.warnings)."""
    for line in lines:
        print(f"molstress: warning: {line}", file=sys.stderr)


def _run_case(args) -> None:
    from . import config
    from .simulation import Simulation

    if (args.case is None) == (args.resume is None):
        raise ValueError("give a case or --resume DIR (not both)")
    if args.resume is not None:
        if args.out or args.overwrite:
            raise ValueError("--resume continues the run in its directory; --out/--overwrite "
                             "do not apply")
        sim = Simulation.resume(args.resume, args.set)
    else:
        out = [f"output.dir={config.toml_string(args.out)}"] if args.out else []
        sets = list(args.set) + out
        cfg = config.load(args.case, sets)
        _warn(_unread(args.case, cfg))
        sim = Simulation(cfg, cfg.output.dir, overwrite=args.overwrite)
    _warn(sim.warnings)
    res = sim.run(progress=False if args.quiet else None)
    try:
        print(f"done: t = {res.state.t:.6g} s after {res.state.step} steps "
              f"({res.steps} in this run, {res.wall_s:.1f} s wall); output in {res.out}",
              flush=True)
    except BrokenPipeError:
        raise  # the reader stopped reading: main's status, as for any command
    except OSError:
        # stdout is gone (EIO: its terminal closed) or full (ENOSPC): the run is done and its
        # files are whole, so its status stays 0; stdout goes to /dev/null, where the flush
        # at exit of what the line left in the buffer cannot fail again
        _quiet_stdout()


def _compile_notice(args):
    """``_jit.compile_notice`` on stderr where a person watches it (a terminal) and the command
    is not ``run --quiet``; nothing otherwise."""
    import contextlib

    from . import _jit

    if getattr(args, "quiet", False) or not getattr(sys.stderr, "isatty", lambda: False)():
        return contextlib.nullcontext()
    return _jit.compile_notice(sys.stderr)


class _Told(Exception):
    """The command failed and has told why already."""


def main(argv: list[str] | None = None) -> int:
    _escape_unencodable()
    args = _parser().parse_args(argv)
    try:
        with _compile_notice(args):
            _run(args)
    except _Told:
        return EXIT_ERROR
    except BrokenPipeError:
        # the reader stopped reading (molstress info RUN | head): no error, as for cat, whose
        # SIGPIPE status this is
        _quiet_stdout()
        return EXIT_PIPE
    except Exception as exc:  # noqa: BLE001 - the CLI's one-line contract
        from .simulation import Interrupted, SimulationError

        if not isinstance(exc, (ValueError, OSError, SimulationError, Interrupted,
                                MemoryError)):
            raise
        msg = describe(exc)
        if isinstance(exc, MemoryError):      # numpy's says how much: "Unable to allocate …"
            msg = f"out of memory{f' ({msg})' if msg else ''}"
        if isinstance(exc, Interrupted):
            _tell(f"molstress: {msg}")
            return 130
        _tell(f"molstress: error: {msg}")
        return EXIT_ERROR
    except KeyboardInterrupt:
        _tell("molstress: interrupted")
        return 130
    return 0


def _escape_unencodable() -> None:
    """A character that stdout's or stderr's encoding lacks (Δ, µ, … where the locale is ASCII
    or Latin-1, or PYTHONIOENCODING says so) is written as its escape, \\u0394, where it
    failed the command: ``check``'s comments carry such characters. The escapes are TOML's
    (\\u00b5, not Python's \\xb5), so that a string value of ``check``'s output still reads
    back. A byte of a file's name that is not UTF-8 is written as that byte, as ls and cat
    write the name (Python holds it as a lone surrogate, which was shown as \\udcff)."""
    codecs.register_error(_ESCAPE, _toml_escape)
    for stream in (sys.stdout, sys.stderr):
        reconfigure = getattr(stream, "reconfigure", None)    # not on every replaced stream
        if reconfigure is not None:
            reconfigure(errors=_ESCAPE)


_ESCAPE = "molstress.toml_escape"


def _toml_escape(err: UnicodeEncodeError) -> tuple[str | bytes, int]:
    """The characters ``err`` could not encode as TOML's \\uXXXX or \\UXXXXXXXX escapes;
    from the first, a run of the surrogates U+DC80 … U+DCFF as the bytes 0x80 … 0xFF they
    stand for (PEP 383's surrogateescape, which ``os.fsdecode`` and sys.argv use)."""
    bad = err.object[err.start:err.end]
    run = len(bad) - len(bad.lstrip(_ESCAPED_BYTES))
    if run:
        return bytes(ord(c) - 0xDC00 for c in bad[:run]), err.start + run
    return "".join(f"\\u{ord(c):04x}" if ord(c) <= 0xFFFF else f"\\U{ord(c):08x}"
                   for c in bad), err.end


#: the lone surrogates by which Python holds the bytes of a name that are not UTF-8
_ESCAPED_BYTES = "".join(map(chr, range(0xDC80, 0xDD00)))


def _quiet_stdout() -> None:
    """stdout to /dev/null, so that its flush at exit is quiet where its reader is gone."""
    os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())


def _tell(line: str) -> None:
    """The closing line on stderr, unless stderr is gone (the terminal closed: a run's
    SIGHUP), which must not turn a checkpointed stop's status 130 into a traceback's 1."""
    try:
        print(line, file=sys.stderr)
    except OSError:
        pass


if __name__ == "__main__":
    raise SystemExit(main())
