"""eaplan.fleet_report writes the very bytes of `eaplan fleet report`, refuses bad input with
the CLI's message, and leaves no file when it fails."""

from __future__ import annotations

import pytest

import eaplan


@pytest.fixture(scope="module")
def fleet_file(cli, tmp_path_factory):
    path = tmp_path_factory.mktemp("report") / "fleet.toml"
    out = cli.run("fleet", "init")
    assert out.returncode == 0, out.stderr
    path.write_text(out.stdout)
    return path


def test_fleet_report_writes_the_cli_bytes(cli, fleet_file, tmp_path):
    b = tmp_path / "b.toml"
    b.write_text(fleet_file.read_text().replace("initial = 1 ", "initial = 3 "))
    for extra, kwargs in [
        ((), {}),
        (("--draws", "4", "--seed", "2"), {"draws": 4, "seed": 2}),
        (("--compare", str(b)), {"compare": b}),
    ]:
        cli_out = tmp_path / "cli.html"
        p = cli.run("fleet", "report", "--fleet", str(fleet_file), "--out", str(cli_out), *extra)
        assert p.returncode == 0, p.stderr
        py_out = tmp_path / "py.html"
        headline = eaplan.fleet_report(fleet_file, py_out, **kwargs)
        assert headline == p.stdout.splitlines()[0]
        assert py_out.read_bytes() == cli_out.read_bytes(), extra
        assert f'<p id="headline">{headline}</p>' in py_out.read_text()


def test_fleet_report_bad_input_is_the_cli_message_and_leaves_no_file(cli, fleet_file, tmp_path):
    out = tmp_path / "r.html"
    missing = tmp_path / "missing.toml"
    want = cli.error("fleet", "report", "--fleet", str(missing), "--out", str(out))
    with pytest.raises(ValueError) as e:
        eaplan.fleet_report(missing, out)
    assert str(e.value) == want
    nowhere = tmp_path / "no-such-folder" / "r.html"
    want = cli.error("fleet", "report", "--fleet", str(fleet_file), "--out", str(nowhere))
    with pytest.raises(ValueError) as e:
        eaplan.fleet_report(fleet_file, nowhere)
    assert str(e.value) == want and "cannot write the report" in want
    with pytest.raises(ValueError, match="draws"):
        eaplan.fleet_report(fleet_file, out, draws=0)
    with pytest.raises(TypeError, match="out must be a str or an os.PathLike"):
        eaplan.fleet_report(fleet_file, 3)  # type: ignore[arg-type]
    assert sorted(p.name for p in tmp_path.iterdir()) == []
