"""`selftrig export-c`: writes the C files, refuses what it cannot export with exit 2."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest
from cli_helpers import write_problem

from selftrig.cli import main


def test_export_c_writes_files_that_compile(tmp_path: Path) -> None:
    """The four files are written; with a C compiler, main.c's reference vectors pass."""
    problem = write_problem(tmp_path)
    out = tmp_path / "c"
    assert main(["export-c", str(problem), "--out", str(out), "--prefix", "tiny", "-q"]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == ["main.c", "tiny.c", "tiny.h", "tiny_data.c"]
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler found: the generated files were not compiled")
    exe = out / "demo"
    subprocess.run([cc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-O2", "main.c", "tiny.c",
                    "tiny_data.c", "-o", str(exe)], cwd=out, check=True)
    assert subprocess.run([str(exe)], check=False, cwd=out, capture_output=True).returncode == 0


def test_export_c_refuses_three_inputs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A problem with three inputs is refused at export time: one line, exit 2."""
    text = (Path(write_problem(tmp_path)).read_text()
            .replace("B = [[0.125], [0.5]]", "B = [[0.125, 0.1, 0.0], [0.5, 0.0, 0.1]]")
            .replace("input = { box = { lower = [-1.0], upper = [1.0] } }",
                     "input = { box = { lower = [-1.0, -1.0, -1.0], upper = [1.0, 1.0, 1.0] } }")
            .replace("R = [[0.1]]", "R = [[0.1, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.1]]"))
    problem = write_problem(tmp_path, text, "three.toml")
    rc = main(["export-c", str(problem), "--out", str(tmp_path / "c3"), "-q"])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert "input" in err and err.count("\n") == 1
