"""The first hour of a new user: the compile notice, the next steps after the main job, bound hits,
`mcatune mcas`, the CLI options that were missing, and the units of the outputs."""

from __future__ import annotations

import importlib
import sys

import pytest

from service.cli import main


def run_cli(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


# -- the compile notice ------------------------------------------------------------------------------
def test_uncached_kernels_counts_a_kernel_until_its_first_call_caches_it(tmp_path, monkeypatch):
    import mcas.kernels as kernels

    (tmp_path / "fh_kernel_mod.py").write_text(
        "from mcas.kernels import compiled\n\n@compiled\ndef twice(x):\n    return 2.0 * x\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(kernels, "KERNELS", [])
    mod = importlib.import_module("fh_kernel_mod")
    try:
        assert kernels.uncached_kernels(("fh_kernel_mod",)) == 1
        assert kernels.uncached_kernels(("criteria",)) == 0          # filtered by module
        assert mod.twice(1.5) == 3.0                                  # compiles, writes the cache
        assert kernels.uncached_kernels(("fh_kernel_mod",)) == 0
    finally:
        sys.modules.pop("fh_kernel_mod", None)


@pytest.mark.parametrize("uncached, said", [(3, True), (0, False)])
def test_simulate_says_it_compiles_only_when_the_kernels_are_not_cached(capsys, monkeypatch, uncached, said):
    import mcas.kernels as kernels
    from service.cli_common import COMPILE_NOTICE, EVERY_RIDE_KERNELS

    seen = []
    monkeypatch.setattr(kernels, "uncached_kernels", lambda modules: seen.append(modules) or uncached)
    code, _, err = run_cli(capsys, "simulate", "--mca", "clrn")
    assert code == 0 and seen == [EVERY_RIDE_KERNELS]
    assert (COMPILE_NOTICE in err) is said
    assert ("compiling numerical kernels (once per install" in err) is said
