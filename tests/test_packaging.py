"""The package as a user installs it: conf/ inside, entry points from any directory."""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile

from tests.conftest import CONF, REPO


def test_the_wheel_ships_every_config(tmp_path):
    # Built from a copy: setuptools writes build/ beside the sources.
    src = tmp_path / "src"
    shutil.copytree(REPO / "ctxnet", src / "ctxnet",
                    ignore=shutil.ignore_patterns("__pycache__"))
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(REPO / name, src / name)
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                    "-q", "-w", str(tmp_path), str(src)], check=True, capture_output=True)
    wheel = next(tmp_path.glob("ctxnet-*.whl"))
    names = set(zipfile.ZipFile(wheel).namelist())
    configs = {f"ctxnet/conf/{p.relative_to(CONF).as_posix()}" for p in CONF.rglob("*.yaml")}
    assert len(configs) > 30 and configs <= names, sorted(configs - names)[:5]
    assert "ctxnet/conf/__init__.py" in names


def test_summary_runs_from_any_directory(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "ctxnet.jobs.summary", "data.n_subjects=1", "data.n_trials=1",
         "data.trial_seconds=1"], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "| A1 | 2 | 2 | 2 | 2 | 2 | 2 |" in result.stdout
    assert not list(tmp_path.iterdir())  # nothing written where it was started
