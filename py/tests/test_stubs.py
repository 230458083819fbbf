"""The type stubs match the built module (mypy.stubtest), and optional imports stay lazy."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def test_stubtest():
    p = subprocess.run(
        [
            sys.executable, "-m", "mypy.stubtest",
            "--mypy-config-file", str(HERE / "mypy.ini"),
            "--allowlist", str(HERE / "stubtest-allowlist.txt"),
            "eaplan",
        ],
        capture_output=True, text=True, check=False, cwd=HERE,
    )
    assert p.returncode == 0, p.stdout + p.stderr


def test_matplotlib_and_dask_are_imported_lazily():
    code = (
        "import sys, eaplan, eaplan.plot, eaplan.dask\n"
        "assert 'matplotlib' not in sys.modules\n"
        "assert 'distributed' not in sys.modules and 'pandas' not in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_every_public_function_has_resolvable_type_hints():
    # The signatures' names (numpy, os, Mapping...) resolve at run time, so tools that read
    # annotations (typing.get_type_hints: sphinx, typer, pydantic) see the real types.
    import inspect
    import typing

    import eaplan

    functions = [getattr(eaplan, n) for n in eaplan.__all__ if inspect.isfunction(getattr(eaplan, n))]
    assert len(functions) >= 20
    for f in functions:
        hints = typing.get_type_hints(f)
        assert "return" in hints, f.__name__
