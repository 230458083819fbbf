"""Every ```python block of README.md and py/README.md runs as written.

Each block is written to a script and run with this interpreter (the one the wheel is installed
in) in a scratch directory, with a timeout. The repository's top-level entries are linked into
the scratch directory, so a block can read repository files by their documented relative paths
(``tests/data/...``) while the files it writes stay out of the checkout. A block preceded by the
line ``<!-- no-run -->`` (blank lines between are allowed) is skipped: it needs something the
tests do not have, such as a real Dask scheduler.

The extraction is generic: it follows the blocks as the READMEs change. The companion for shell
blocks is ``cli/tests/readme.rs``.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
READMES = [ROOT / "README.md", ROOT / "py" / "README.md"]
NO_RUN = "<!-- no-run -->"
LANGUAGES = {"python", "py", "python3"}
TIMEOUT_S = 600
# Top-level entries not linked into the scratch directory.
NOT_LINKED = {".git", "target", ".venv", ".venv-test"}

_FENCE = re.compile(r"^\s*(?P<fence>`{3,}|~{3,})\s*(?P<info>[^`\s]*)")


def code_blocks(text: str) -> list[tuple[int, str, str, bool]]:
    """``(line, language, code, runnable)`` of every fenced block of a Markdown text.

    ``line`` is the 1-based line of the opening fence; ``runnable`` is false when the nearest
    non-blank line before the fence is ``<!-- no-run -->``.
    """
    lines = text.splitlines()
    blocks = []
    i = 0
    while i < len(lines):
        m = _FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        fence = m["fence"]
        j = i + 1
        while j < len(lines) and not (
            lines[j].strip().startswith(fence[0] * len(fence))
            and lines[j].strip().strip(fence[0]) == ""
        ):
            j += 1
        body = textwrap.dedent("\n".join(lines[i + 1 : j]))
        before = next((line.strip() for line in reversed(lines[:i]) if line.strip()), "")
        blocks.append((i + 1, m["info"].lower(), body + "\n", before != NO_RUN))
        i = j + 1
    return blocks


def _cases() -> list[tuple[str, int, str]]:
    cases = []
    for path in READMES:
        if not path.is_file():
            continue
        for line, lang, code, runnable in code_blocks(path.read_text(encoding="utf-8")):
            if lang in LANGUAGES and runnable:
                cases.append((str(path.relative_to(ROOT)), line, code))
    return cases


CASES = _cases()


def test_the_extractor_finds_blocks_and_honours_no_run():
    doc = textwrap.dedent(
        """\
        text
        ```python
        print(1)
        ```

        <!-- no-run -->

        ```python
        raise SystemExit(1)
        ```
        * item

          ```sh
          eaplan --help
          ```
        ````text
        ```python
        nested, not a block
        ```
        ````
        """
    )
    blocks = code_blocks(doc)
    assert [(b[0], b[1], b[3]) for b in blocks] == [
        (2, "python", True),
        (8, "python", False),
        (13, "sh", True),
        (16, "text", True),
    ]
    assert blocks[0][2] == "print(1)\n"
    assert blocks[2][2] == "eaplan --help\n"


def test_the_readmes_have_python_blocks():
    # A runner that finds nothing would pass while testing nothing.
    assert CASES, f"no runnable ```python block in {[str(p) for p in READMES]}"


def _scratch(tmp_path: Path) -> Path:
    for entry in ROOT.iterdir():
        if entry.name in NOT_LINKED or entry.name.startswith(".venv"):
            continue
        try:
            (tmp_path / entry.name).symlink_to(entry, target_is_directory=entry.is_dir())
        except OSError:  # no symlinks here (e.g. Windows without the privilege)
            pytest.skip("cannot link the repository into the scratch directory")
    return tmp_path


@pytest.mark.parametrize(
    ("readme", "line", "code"), CASES, ids=[f"{r}:{n}" for r, n, _ in CASES]
)
def test_python_block_runs(readme: str, line: int, code: str, tmp_path: Path) -> None:
    cwd = _scratch(tmp_path)
    script = cwd / "readme_block.py"
    script.write_text(code, encoding="utf-8")
    env = dict(os.environ)
    env.setdefault("MPLBACKEND", "Agg")  # a block that plots must not need a display
    try:
        p = subprocess.run(
            [sys.executable, script.name],
            cwd=cwd,
            env=env,
            capture_output=True,
            text=True,
            timeout=TIMEOUT_S,
            check=False,
        )
    except subprocess.TimeoutExpired:
        pytest.fail(f"{readme}:{line}: the block ran longer than {TIMEOUT_S} s")
    assert p.returncode == 0, (
        f"{readme}:{line}: the block exited {p.returncode}\n"
        f"--- code\n{code}--- stdout\n{p.stdout}--- stderr\n{p.stderr}"
    )
