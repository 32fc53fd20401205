"""The README held to the code it describes: the command-line synopsis, the make targets, the
configuration keys it names and its library example."""

import argparse
import dataclasses
import re
import shutil

import numpy as np
import pytest

from molstress import cli, kernels
from molstress.cli import main
from molstress.config.schema import SECTIONS

from .conftest import REPO, gizmo_snapshot

README = (REPO / "README.md").read_text(encoding="utf-8")


def _block(heading: str, lang: str) -> str:
    """The first ``lang`` code block after the line ``heading``."""
    section = README.split(f"\n{heading}\n", 1)[1]
    return re.search(rf"```{lang}\n(.*?)```", section, re.S).group(1)


def _synopsis() -> dict[str, set[str]]:
    """Subcommand -> the options its synopsis lines name (a line that does not start with
    ``molstress`` continues the one before)."""
    named: dict[str, set[str]] = {}
    command = None
    for line in _block("## Command line", "sh").splitlines():
        if line.startswith("molstress "):
            command = line.split()[1]
        named.setdefault(command, set()).update(re.findall(r"--[A-Za-z][A-Za-z-]*", line))
    return named


def _subcommands() -> dict[str, set[str]]:
    """Subcommand -> the long options its parser takes (--help aside)."""
    sub = next(a for a in cli._parser()._actions if isinstance(a, argparse._SubParsersAction))
    return {name: {s for a in p._actions for s in a.option_strings
                   if s.startswith("--") and s != "--help"}
            for name, p in sub.choices.items()}


@pytest.mark.nojit
def test_the_synopsis_names_every_subcommand_and_option_the_parser_takes():
    """Each subcommand's synopsis lists exactly the options it takes: none it refuses, none
    left out (the nozzle's --n-ngb and --kernel once were)."""
    assert _synopsis() == _subcommands()


@pytest.mark.nojit
def test_the_cli_docstring_names_every_subcommand():
    listed = re.search(r"\{(.*?)\}", cli.__doc__).group(1).split(",")
    assert sorted(listed) == sorted(_subcommands())


def test_the_library_example_runs_on_gizmos_snapshot(tmp_path, monkeypatch):
    """The README's example, as printed, on GIZMO's own snapshot_002.hdf5 (10⁴ particles,
    Δl = 420 µm): its H is the support radius of N_NGB = 32, its kernel density is the mass per
    area m/Δl², and its principal stresses and split reassemble τ_mol (Eqs. 21–24, 26). The
    fields that ``molstress analyze`` wrote of it, read back, are those of the same H."""
    shutil.copy(gizmo_snapshot("snapshot_002.hdf5"), tmp_path / "snapshot_002.hdf5")
    monkeypatch.chdir(tmp_path)
    assert main(["analyze", "snapshot_002.hdf5", "--no-figures"]) == 0
    scope: dict = {}
    exec(_block("## Library", "python"), scope)
    snap, H, f, pr, sp, dev = (scope[k] for k in ("snap", "H", "f", "pr", "sp", "dev"))
    assert H == pytest.approx(np.sqrt(32 / np.pi) * 420e-6, rel=1e-12)    # π H² n = N_NGB
    assert H == kernels.support_radius(32, 420e-6, dim=2)
    np.testing.assert_allclose(f.rho, snap.m[0] / 420e-6**2, rtol=2e-3)
    tau = f.tau
    assert tau.shape == (snap.n, 2, 2) and np.abs(tau).max() > 0
    scale = np.abs(tau).max()
    np.testing.assert_allclose(sp + dev, tau, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(np.trace(dev, axis1=1, axis2=2), 0.0, atol=1e-12 * scale)
    # columns of pr.directions are the principal directions: τ = Σ_k τ_k t_k t_k
    rebuilt = np.einsum("nik,nk,njk->nij", pr.directions, pr.values, pr.directions)
    np.testing.assert_allclose(rebuilt, tau, rtol=0, atol=1e-10 * scale)
    ff = scope["ff"]
    assert ff.meta["time"] == snap.time == 0.01
    np.testing.assert_allclose(ff.fields.H, H, rtol=1e-12)   # N_NGB and spacing, the header's
    np.testing.assert_allclose(ff.fields.tau, tau, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(ff.principal.values, pr.values, rtol=0, atol=1e-9 * scale)


@pytest.mark.nojit
def test_the_set_up_names_every_make_target():
    phony = re.search(r"^\.PHONY:(.*)$", (REPO / "Makefile").read_text(), re.M).group(1).split()
    setup = README.split("\n## Set-up\n", 1)[1].split("\n## ", 1)[0]
    assert {t for t in phony if f"make {t}" not in setup} == set()


@pytest.mark.nojit
def test_every_setting_the_readme_names_is_a_config_key():
    named = set(re.findall(rf"\b({'|'.join(SECTIONS)})\.([a-z][a-z0-9_]*)", README))
    assert len(named) > 20
    assert {f"{s}.{k}" for s, k in named
            if k not in {f.name for f in dataclasses.fields(SECTIONS[s])}} == set()
