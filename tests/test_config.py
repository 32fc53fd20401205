"""Case files: one source of defaults, overrides, and one-line errors before any compilation."""

import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from molstress import config
from molstress.config.schema import Config

from .conftest import GIZMO_DATA


@pytest.mark.nojit
def test_builtin_kolmogorov_is_table_1():
    cfg = config.load("kolmogorov")
    assert cfg.domain.lengths == [0.042, 0.042] and cfg.lattice.spacing == 125e-6
    f, fo = cfg.fluid, cfg.forcing
    assert (f.rho_ref, f.p_ref, f.c_s, f.nu) == (1000.0, 400.0, 2.0, 1.6e-6)
    assert (fo.chi, fo.k2, fo.mu) == (1.75, 1047.2, 0.7)
    assert cfg.time.t_end == 8.4 and cfg.initial.velocity == "rest"
    assert cfg.kernel.name == "wendland_c4" and cfg.kernel.n_ngb == 32
    # the defaults are Table I as well: the case file and the schema agree
    d = Config()
    assert (d.fluid, d.forcing, d.kernel) == (cfg.fluid, cfg.forcing, cfg.kernel)


@pytest.mark.nojit
@pytest.mark.parametrize("name", config.BUILTIN)
def test_builtin_cases_resolve_and_round_trip(name, tmp_path):
    cfg = config.load(name)
    text = config.format_config(cfg)
    path = tmp_path / "case.toml"
    path.write_text(text)
    assert config.load(path) == cfg
    assert config.from_dict(cfg.as_dict()) == cfg


@pytest.mark.nojit
def test_a_case_file_is_named_by_its_file_and_has_its_own_output_directory(tmp_path):
    """A case file that does not name itself takes its file's stem as its name, and output.dir
    defaults to runs/NAME: two case files no longer share runs/kolmogorov under the name
    'default'. A name or an output.dir given is kept."""
    wide = tmp_path / "wide-box.toml"
    wide.write_text("[time]\nt_end = 1.0\n")
    cfg = config.load(wide)
    assert (cfg.case, cfg.output.dir) == ("wide-box", "runs/wide-box")
    named = tmp_path / "x.toml"
    named.write_text('case = "mine"\n')
    assert config.load(named).output.dir == "runs/mine"
    assert config.load(named, ['output.dir="elsewhere"']).output.dir == "elsewhere"
    assert {n: config.load(n).output.dir for n in config.BUILTIN} == {
        "kolmogorov": "runs/kolmogorov", "kolmogorov-laminar": "runs/kolmogorov-laminar",
        "kolmogorov-demo": "demo-output/kolmogorov-demo", "taylor-green": "runs/taylor-green"}


@pytest.mark.nojit
@pytest.mark.parametrize("case", ["", ".", "..", "../elsewhere", "a/b", "/tmp/x"])
def test_a_case_is_a_name_not_a_path(tmp_path, case):
    """The case names the default output directory runs/CASE, which must be one of its own
    under runs/: "" and "." would make runs/ itself the run directory, "../x" and "/tmp/x"
    lie outside it. Such a case is refused, naming output.dir, which sets a path; with
    output.dir given the case is still refused (it is also the run's name in its files)."""
    path = tmp_path / "c.toml"
    path.write_text(f"case = {config.toml_string(case)}\n")
    for sets in ([], ['output.dir="mine"']):
        with pytest.raises(ValueError, match=r"c.toml: case = .* is not a name .*output.dir"):
            config.load(path, sets)
    path.write_text('case = "my case, v2"\n')
    assert config.load(path).output.dir == "runs/my case, v2"


@pytest.mark.nojit
def test_a_relative_initial_snapshot_is_the_working_directorys(tmp_path, monkeypatch):
    """initial.snapshot, relative, is taken from the working directory (as GIZMO's InitCondFile
    and output.dir are), in a case file too. Given in a case file elsewhere, beside which the
    snapshot lies, it is refused with the absolute path that means that one; where neither
    holds it, the error says where relative paths are taken from."""
    (tmp_path / "cases").mkdir()
    case = tmp_path / "cases" / "mine.toml"
    case.write_text('[initial]\nsnapshot = "ic.hdf5"\n')
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ValueError, match=r"initial.snapshot: no such file .*\(a relative path is "
                                         r"taken from the working directory\)"):
        config.load(case)
    shutil.copy(GIZMO_DATA / "snapshot_000.hdf5", tmp_path / "cases" / "ic.hdf5")
    beside = config.toml_string(str(tmp_path / "cases" / "ic.hdf5"))
    with pytest.raises(ValueError, match=re.escape(
            f"initial.snapshot = 'ic.hdf5' is not in the working directory, {tmp_path}, which a "
            f"relative path is taken from; the case file's directory holds one: give "
            f"initial.snapshot = {beside}")):
        config.load(case)
    monkeypatch.chdir(tmp_path / "cases")
    assert config.load("mine.toml").initial.snapshot == str(tmp_path / "cases" / "ic.hdf5")


@pytest.mark.nojit
@settings(max_examples=300, deadline=None)
@given(text=st.text(st.characters(codec="utf-8")))
def test_any_text_is_written_as_a_toml_string_that_reads_back(text):
    """Any text that UTF-8 holds (control characters, DEL, quotes, backslashes, line breaks,
    characters beyond the BMP) is a TOML basic string that tomllib reads back to it: JSON's
    escapes are TOML's, but JSON leaves DEL (U+007F) bare, which TOML forbids."""
    assert tomllib.loads(f"k = {config.toml_string(text)}")["k"] == text
    assert tomllib.loads(f"k = {config.toml_string(text + chr(0x7F))}")["k"] == text + "\x7f"


@pytest.mark.nojit
@settings(max_examples=300, deadline=None)
@given(text=st.text(st.characters(codec="utf-8")) | st.sampled_from(
    ["[old]/s.hdf5", "2024", "true", "1e5", "'q'", '"q"', "{a", " pad ", "", "a=b", "#x"]))
def test_a_set_item_that_a_message_gives_reads_back_as_its_string(text):
    """``set_option`` writes the --set item of a command that a message prints (start a run
    from a snapshot): bare where that reads back as the string, TOML-quoted where it would not
    (a path that opens with a quote or '[', space at either end)."""
    item = config.set_option("initial.snapshot", text)
    assert config._parse_set(item) == {"initial": {"snapshot": text}}
    if text in ("[old]/s.hdf5", "'q'", " pad "):
        assert item == f"initial.snapshot={config.toml_string(text)}"
    if text in ("2024", "true", "a=b", "#x") or text.isalpha():
        assert item == f"initial.snapshot={text}"


@pytest.mark.nojit
@pytest.mark.parametrize("value,why", [
    ('"run1', "Unterminated string"),
    ("'run1", "Expected \"'\""),
    ('"C:\\q"', "Unescaped '\\' in a string"),
    ("[0.042, 0.042", "Unclosed array"),
    ("{a = 1", "Unclosed inline table"),
    ('"a\x7fb"', "Illegal character"),
])
def test_a_set_value_that_opens_as_toml_must_be_toml(value, why):
    """A --set value that opens as a TOML string, array or table does was taken, when it was
    not valid TOML, as a bare word: output.dir='"run1' named a directory '"run1', and an
    unclosed array was a type error. It is an error that names the key and TOML's reason;
    bare words are still strings."""
    with pytest.raises(ValueError, match=re.escape(
            f"--set output.dir: {value!r} is not a TOML value ({why}") + r".*\); only a bare "
            r"word is taken as a string$"):
        config.load("taylor-green", [f"output.dir={value}"])
    assert config.load("taylor-green", ["output.dir=my run"]).output.dir == "my run"
    assert config.load("taylor-green", ['output.dir="run1"']).output.dir == "run1"


@pytest.mark.nojit
def test_text_that_utf_8_cannot_hold_is_refused_by_name(tmp_path):
    """A byte that is not UTF-8, in a command-line argument or a file's name, reaches Python as
    a lone surrogate, which no TOML file holds: such a run could not write its config.toml
    (it failed there with "'utf-8' codec can't encode character '\\udcff'", after making its
    directory). It is refused before, naming the key and the bytes."""
    latin = os.fsdecode(b"caf\xe9")
    with pytest.raises(ValueError, match=re.escape(
            "output.dir = b'caf\\xe9' is not UTF-8 text (a byte of the command line or of a "
            "file's name that is not UTF-8): a run keeps its configuration in TOML, which is "
            "UTF-8; give it a UTF-8 name")):
        config.load("taylor-green", [f'output.dir="{latin}"'])
    with pytest.raises(ValueError, match=re.escape("initial.snapshot = b'")):
        config.load("taylor-green", [f'initial.snapshot="{latin}.hdf5"'], new=False)
    case = tmp_path / f"{latin}.toml"
    case.write_text("[time]\nt_end = 0.1\n")
    with pytest.raises(ValueError, match=re.escape(
            "case = b'caf\\xe9' is not UTF-8 text") + ".*a UTF-8 name or a case key"):
        config.load(case)
    case.write_text('case = "cafe"\n')
    assert config.load(case).output.dir == "runs/cafe"


@pytest.mark.nojit
def test_check_quotes_strings_as_toml(tmp_path):
    """A directory with a backslash, a quote or a newline in its name is written by check as a
    TOML string that reads back to the same configuration."""
    odd = 'C:\\runs\\"first"\nsecond'
    cfg = config.load("taylor-green", [f"output.dir={config.toml_string(odd)}"])
    assert cfg.output.dir == odd
    path = tmp_path / "case.toml"
    path.write_text(config.format_config(cfg))
    assert config.load(path) == cfg


@pytest.mark.nojit
@pytest.mark.parametrize("sets,key,why", [
    (["scheme.name=mfm", "scheme.viscosity=mcg"], "scheme.viscosity = 'mcg'", "MFM takes"),
    (["scheme.slope_limiter=aggressive"], "scheme.slope_limiter = 'aggressive'",
     "scheme wcsph has no slope limiter"),
    (["scheme.edac_alpha=1"], "scheme.edac_alpha = 1.0", "scheme.pressure is not \"edac\""),
    (["initial.amplitude=0.5"], "initial.amplitude = 0.5", "initial.velocity is \"rest\""),
    (["lattice.seed=3"], "lattice.seed = 3", "lattice.jitter is 0"),
    (["time.dt=1e-6", "time.cfl=0.2"], "time.cfl = 0.2", "time.dt fixes the step"),
    (["fluid.nu=0", "time.cfl_visc=0.1"], "time.cfl_visc = 0.1", "no viscous limit"),
    (["forcing.chi=0", "forcing.k2=500"], "forcing.k2 = 500.0", "forcing.chi is 0"),
    ([f'initial.snapshot="{GIZMO_DATA / "snapshot_000.hdf5"}"', "lattice.spacing=420e-6",
      "lattice.jitter=0.1"], "lattice.jitter = 0.1", "come from initial.snapshot"),
])
def test_settings_that_are_not_read_are_named(sets, key, why):
    """A value given that the configuration does not read is reported with why (it is more
    likely a mistake than a wish); the same key at its default, or read, is not."""
    found = config.unread(config.load("kolmogorov", sets))
    assert len(found) == 1 and found[0].startswith(f"{key} is not read: ") and why in found[0]


@pytest.mark.nojit
def test_what_a_builtin_case_sets_is_not_reported_as_unread():
    """taylor-green sets initial.velocity and amplitude; a run of it from a snapshot does not
    read them, but the user did not give them: against the case itself only the --set
    overrides count."""
    snap = f'initial.snapshot="{GIZMO_DATA / "snapshot_000.hdf5"}"'
    sets = [snap, "domain.lengths=[0.042, 0.042]", "lattice.spacing=420e-6"]
    cfg = config.load("taylor-green", sets)
    assert len(config.unread(cfg)) == 2                        # against the schema's defaults
    assert config.unread(cfg, config.load("taylor-green")) == []
    cfg = config.load("taylor-green", [*sets, "initial.amplitude=2"])
    assert config.unread(cfg, config.load("taylor-green")) == [
        "initial.amplitude = 2.0 is not read: the particles and velocities come from "
        "initial.snapshot"]


@pytest.mark.nojit
def test_the_builtin_cases_and_read_settings_are_not_reported():
    assert [config.unread(config.load(n)) for n in config.BUILTIN] == [[]] * len(config.BUILTIN)
    used = ["scheme.name=mfm", "scheme.slope_limiter=aggressive", "initial.velocity=kolmogorov",
            "initial.amplitude=0.5", "lattice.jitter=0.1", "lattice.seed=3", "time.cfl=0.2"]
    assert config.unread(config.load("kolmogorov", used)) == []
    r = subprocess.run([sys.executable, "-m", "molstress", "check", "kolmogorov", "--set",
                        "scheme.name=mfm", "--set", "scheme.viscosity=mcg"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.startswith('case = "kolmogorov"')
    assert r.stderr.splitlines() == ["molstress: warning: scheme.viscosity = 'mcg' is not "
                                     "read: MFM takes the viscous stress at its faces"]


@pytest.mark.nojit
def test_overrides():
    cfg = config.load("kolmogorov", ["time.t_end=1.5", "scheme.viscosity=mcg",
                                      "domain.lengths=[0.021, 0.021]", "output.progress=false"])
    assert cfg.time.t_end == 1.5 and cfg.scheme.viscosity == "mcg"
    # the bounds of the magnitudes taken, and 0, are values like any other
    edges = config.load("kolmogorov", ["fluid.nu=1e-100", "forcing.mu=0", "fluid.c_s=1e100"])
    assert (edges.fluid.nu, edges.forcing.mu, edges.fluid.c_s) == (1e-100, 0.0, 1e100)
    assert cfg.domain.lengths == [0.021, 0.021] and cfg.output.progress is False
    assert isinstance(config.load("kolmogorov", ["time.t_end=2"]).time.t_end, float)
    # a bare word is the string a text key asks for, where TOML would read a date, a number
    # or a boolean ("output.dir must be a string, not datetime.date(2024, 1, 1)"); quoted,
    # it is TOML's string; spaces around the key's parts are TOML's too
    for word in ["2024-01-01", "2024", "true", "1e5", "12:30:00"]:
        assert config.load("kolmogorov", [f"output.dir={word}"]).output.dir == word
        assert config.load("kolmogorov", [f'output.dir="{word}"']).output.dir == word
    assert config.load("kolmogorov", [" time . t_end = 2"]).time.t_end == 2.0
    with pytest.raises(ValueError, match="output.progress must be true or false, not 'yes'"):
        config.load("kolmogorov", ["output.progress=yes"])


@pytest.mark.nojit
@pytest.mark.parametrize("sets,msg", [
    (["time.t_ed=1"], "unknown key time.t_ed (did you mean 't_end'?)"),
    (["tme.t_end=1"], "unknown section [tme] (did you mean 'time'?)"),
    # case is ignored in the suggestion: 'MFM' had none
    (["TIME.t_end=1"], "unknown section [TIME] (did you mean 'time'?)"),
    (["time.T_END=1"], "unknown key time.T_END (did you mean 't_end'?)"),
    (["scheme.name=MFM"], "unknown scheme.name 'MFM' (did you mean 'mfm'?); choose from mfm, "
     "wcsph"),
    (["kernel.name=Wendland_C4"], "unknown kernel 'Wendland_C4' (did you mean 'wendland_c4'?)"),
    (["time.t_end=soon"], "time.t_end must be a number"),
    (["output.progress=1"], "output.progress must be true or false"),
    (["lattice.spacing=-1e-4"], "lattice.spacing must be > 0"),
    (["kernel.n_ngb=2e6"], "larger than half the smallest box length"),
    (["kernel.name=wendland_c3"], "unknown kernel 'wendland_c3'"),
    (["scheme.name=xyz"], "unknown scheme.name 'xyz'; choose from mfm, wcsph"),
    (["scheme.viscosity=morriss"],
     "unknown scheme.viscosity 'morriss' (did you mean 'morris'?); choose from mcg, morris"),
    (["initial.velocity=taylorgreen"], "unknown initial.velocity 'taylorgreen' (did you mean "
     "'taylor_green'?); choose from kolmogorov, rest, taylor_green"),
    (["lattice.spacing=1.1e-4"], "not a whole number of lattice.spacing"),
    (["domain.lengths=[0.042, inf]"], "domain.lengths must be finite, not [0.042, inf]"),
    (["domain.lengths=[0.042, nan]"], "domain.lengths must be finite, not [0.042, nan]"),
    # squares and cubes beyond float64: an OverflowError and a ZeroDivisionError at the start
    (["fluid.c_s=1e300"], "fluid.c_s = 1e+300 is beyond the magnitudes molstress takes (1e-100 "
     "to 1e+100 in SI units, or 0)"),
    (["fluid.rho_ref=5e-324"], "fluid.rho_ref = 5e-324 is beyond the magnitudes"),
    (["forcing.mu=-1e-101"], "forcing.mu = -1e-101 is beyond the magnitudes"),
    (["domain.lengths=[0.042, 1e101]"], "domain.lengths[1] = 1e+101 is beyond the magnitudes"),
    # within them, a lattice that no int64 counts
    (["lattice.spacing=1e-30", "domain.lengths=[1, 1]"], "lattice.spacing = 1e-30 m in "
     "domain.lengths = [1.0, 1.0] m makes 1e+60 particles, more than an int64 counts"),
    (["lattice.seed=-1"], "lattice.seed must be >= 0, got -1"),
    (["lattice.jitter=0.6"], "lattice.jitter must be <= 0.5 (of Δl), got 0.6"),
    (["time.t_end"], "--set expects section.key=value"),
    (["initial.velocity=kolmogorov", "initial.amplitude=-2"], "initial.amplitude = -2 m/s is "
     "not below fluid.c_s = 2 m/s (Mach 1): a weakly compressible flow needs U << c_s"),
    (["domain.dim=1", "domain.lengths=[0.042]"],
     "forcing.chi = 1.75 m/s² needs domain.dim >= 2"),
    (["domain.dim=1", "domain.lengths=[0.042]", "forcing.chi=0", "initial.velocity=kolmogorov"],
     "initial.velocity = \"kolmogorov\" (u1 = U sin(k2 x2)) needs domain.dim >= 2"),
    (["domain.dim=3", "domain.lengths=[0.042, 0.042, 0.042]", "lattice.spacing=0.0021",
      "initial.velocity=taylor_green"], "is a 2D vortex; domain.dim is 3"),
    # types and counts (TOML's true is no integer, nor a length)
    (["lattice.seed=1.5"], "lattice.seed must be an integer, not 1.5"),
    (["lattice.seed=true"], "lattice.seed must be an integer, not True"),
    (["domain.lengths=0.042"], "domain.lengths must be a list of numbers, not 0.042"),
    (["domain.lengths=[0.042, true]"], "domain.lengths must be a list of numbers, not [0.042, "
     "True]"),
    (["domain.dim=4"], "domain.dim must be 1, 2 or 3, not 4"),
    (["domain.lengths=[0.042]"], "domain.lengths needs 2 entries, got 1"),
    (["scheme.transport_velocity=true", "kernel.smoothing=adaptive"],
     'scheme.transport_velocity needs kernel.smoothing = "constant"'),
    (["domain.periodic=false"], "domain.periodic = false needs walls, which no scheme has yet"),
])
def test_bad_values(sets, msg):
    with pytest.raises(ValueError) as err:
        config.load("kolmogorov", sets)
    assert msg in str(err.value)


@pytest.mark.nojit
def test_a_line_takes_no_flow_that_varies_along_x2():
    """In 1D the Kolmogorov forcing and velocity, which vary along x2, are refused (above); a
    line at rest without forcing is a case."""
    line = ["domain.dim=1", "domain.lengths=[0.042]", "forcing.chi=0"]
    assert config.load("kolmogorov", line).domain.dim == 1
    assert config.load("kolmogorov-laminar", line).initial.velocity == "rest"


@pytest.mark.nojit
def test_bad_files(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[fluid]\nrho_rf = 1000.0\n')
    with pytest.raises(ValueError, match=r"unknown key fluid.rho_rf \(did you mean 'rho_ref'\?\)"):
        config.load(bad)
    bad.write_text('[fluid\n')
    with pytest.raises(ValueError, match="not valid TOML"):
        config.load(bad)
    for text, why in (('case = 3\n', "case must be a string"),
                      ('fluid = 3\n', r"\[fluid\] must be a table")):
        bad.write_text(text)
        with pytest.raises(ValueError, match=f"^{re.escape(str(bad))}: {why}$"):
            config.load(bad)
    with pytest.raises(ValueError, match="no such case file"):
        config.load(tmp_path / "missing.toml")
    (tmp_path / "folder.toml").mkdir()
    for folder in (tmp_path / "folder.toml", tmp_path):
        with pytest.raises(ValueError, match=f"^{re.escape(str(folder))}: a directory, not a "
                                             f"case file$"):
            config.load(folder)
    bad.write_bytes('case = "caf\xe9"\n'.encode("latin-1"))     # not UTF-8, as TOML must be
    with pytest.raises(ValueError, match=f"^{re.escape(str(bad))}: not UTF-8 text, as TOML "
                                         r"must be \(line 1 holds the byte 0xe9\)$"):
        config.load(bad)
    # the byte-order mark that Windows editors put first is not TOML's, but harmless
    bad.write_bytes(b"\xef\xbb\xbf" + '[time]\nt_end = 2.5 # s\n'.encode())
    assert config.load(bad).time.t_end == 2.5
    with pytest.raises(ValueError, match="did you mean 'taylor-green'"):
        config.load("taylor-gren")


@pytest.mark.nojit
@pytest.mark.parametrize("args,msg", [
    (["run", "kolmogorov", "--set", "fluid.c_ss=1"], "did you mean 'c_s'"),
    (["run", "kolmogorov", "--set", "fluid.nu=fast"], "fluid.nu must be a number"),
    (["run", "kolmogorov", "--set", "lattice.spacing=-0.1"], "lattice.spacing must be > 0"),
    (["run", "kolmogorov", "--set", "kernel.n_ngb=1e7"], "larger than half"),
    (["run", "/no/such/case.toml"], "no such case file"),
    (["check", "kolmogorov", "--set", "time.cfl=0"], "time.cfl must be > 0"),
    (["check", "kolmogorov", "--set", "output.checkpoint_wall=-1"],
     "output.checkpoint_wall must be >= 0"),
    (["run", "--resume", "/no/such/run"], "/no/such/run: no such run directory"),
    (["run", "--resume", str(Path(__file__).parent)], "checkpoint.hdf5: no checkpoint there"),
    # GIZMO's output: a run from its last snapshot goes on from there
    (["run", "--resume", str(GIZMO_DATA)], f"{GIZMO_DATA}: no checkpoint.hdf5 to resume from; "
     f"to go on from its last snapshot, start a run from it: molstress run CASE --set "
     f"initial.snapshot={GIZMO_DATA / 'snapshot_002.hdf5'}"),
    (["run", "--resume", "/no/such/run", "--overwrite"], "--out/--overwrite do not apply"),
    (["run", "--resume", "/no/such/run", "--set", "fluid.nu=0.1"],
     "--set fluid.nu=0.1: a resumed run keeps its configuration but time.t_end, "),
    (["run", "--resume", "/no/such/run", "--set", "time.t_end=9"], "no such run directory"),
    (["run", "kolmogorov", "--set", "scheme.name=mfn"], "did you mean 'mfm'"),
    (["run", "kolmogorov", "--set", "kernel.smoothing=adaptiv"], "did you mean 'adaptive'"),
    (["run", "kolmogorov", "--set", "scheme.density=continuum"], "did you mean 'continuity'"),
    (["run", "kolmogorov", "--set", "scheme.delta=0.1"], "needs scheme.density"),
    (["run", "kolmogorov", "--set", "scheme.slope_limiter=agressive"],
     "did you mean 'aggressive'"),
    (["run", "kolmogorov", "--set", "scheme.delta=-1"], "scheme.delta must be >= 0"),
    (["run", "kolmogorov", "--set", "scheme.name=mfm", "--set", "scheme.density=continuity"],
     "is for plain WCSPH"),
    (["run", "kolmogorov", "--set", "scheme.name=mfm", "--set",
      "scheme.transport_velocity=true"], "is a WCSPH option"),
    (["run", "kolmogorov", "--set", "scheme.name=mfm", "--set", "scheme.low_mach=0"],
     "scheme.low_mach must be in (0, 1]"),
    (["run", "kolmogorov", "--set", "scheme.name=mfm", "--set", "scheme.low_mach=2"],
     "scheme.low_mach must be in (0, 1]"),
    (["run", "kolmogorov", "--set", "scheme.low_mach=0.1"], "is an MFM option"),
    (["run", "kolmogorov", "--set", 'initial.snapshot="/no/such.hdf5"'], "no such file"),
    (["run", "taylor-green", "--set", f'initial.snapshot="{GIZMO_DATA / "snapshot_000.hdf5"}"'],
     "snapshot_000.hdf5: its particles' mass fills 176 % of the box domain.lengths = [1.0, "
     "1.0] m at fluid.rho_ref; is that GIZMO's box?"),
    (["run", "kolmogorov", "--set", "scheme.pressure=edca"], "did you mean 'edac'"),
    (["run", "kolmogorov", "--set", "scheme.pressure=edac"], "with the transport velocity"),
    (["run", "kolmogorov", "--set", "scheme.transport_velocity=true", "--set",
      "scheme.pressure=edac", "--set", "scheme.edac_alpha=-0.5"],
     "scheme.edac_alpha must be >= 0"),
])
def test_cli_errors_are_one_line_and_quick(args, msg):
    # no numba compilation happens before the check: these return in well under a second of
    # compute (a compile would take several)
    r = subprocess.run([sys.executable, "-m", "molstress", *args], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 1
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and msg in lines[0], r.stderr


@pytest.mark.nojit
def test_check_prints_the_resolved_configuration():
    r = subprocess.run([sys.executable, "-m", "molstress", "check", "taylor-green", "--set",
                        "time.t_end=0.5"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0
    assert "t_end = 0.5" in r.stdout and "# simulated time" in r.stdout
    assert 'velocity = "taylor_green"' in r.stdout
