"""Nothing prolong writes into a working tree is committed, and .gitignore covers it (#24)."""

from __future__ import annotations

import inspect
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]

pytestmark = pytest.mark.skipif(shutil.which("git") is None, reason="needs git")


def _git(cwd: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True, timeout=120)


def _default_outs() -> set[str]:
    """Every command's default ``--out`` folder, read off the command's own signature."""
    from prolong.cli import app

    outs = set()
    for command in app.registered_commands:
        parameter = inspect.signature(command.callback).parameters.get("out")
        if parameter is not None and isinstance(parameter.default, str):
            outs.add(parameter.default)
    return outs


def test_no_committed_file_is_one_prolong_writes():
    files = _git(ROOT, "ls-files").stdout.split()
    if not files:
        pytest.skip("not a git checkout")
    outs = _default_outs()
    assert outs, "found no command with an --out folder"
    written = [
        f for f in files if f.split("/")[0] in outs or f.split("/")[-1].startswith(".prolong-")
    ]
    assert written == []
    assert "benchmarks/results.json" not in files


def test_gitignore_covers_what_the_commands_write(tmp_path):
    """The project's .gitignore in a new repository: `prolong run` there with its default
    output folder leaves `git status` clean; every other command's default folder, its lock
    and its staging folders are ignored too."""
    shutil.copy(ROOT / ".gitignore", tmp_path / ".gitignore")
    assert _git(tmp_path, "init", "-q").returncode == 0
    _git(tmp_path, "add", ".gitignore")
    (tmp_path / "s.toml").write_text(
        '[simulation]\nduration_s = 1.0\nsteady_from_s = 0.5\n[supervisor]\nlaw = "off"\n'
    )
    _git(tmp_path, "add", "s.toml")
    r = subprocess.run(
        [sys.executable, "-m", "prolong", "run", "s.toml", "--no-plots"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "prolong-run").is_dir()
    status = _git(tmp_path, "status", "--porcelain", "--untracked-files=all").stdout
    assert [line for line in status.splitlines() if line.startswith("??")] == []
    names = ["benchmarks/results.json", ".venv/x", ".tools/x", ".venv-latest/x"]
    for out in _default_outs():
        names += [f"{out}/results.json", f".{out}.lock", f".{out}.prolong-new-abc/x"]
    r = subprocess.run(
        ["git", "check-ignore", "--no-index", "-v", "-n", *names],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    unignored = [line.split("\t")[-1] for line in r.stdout.splitlines() if line.startswith("::")]
    assert unignored == []
