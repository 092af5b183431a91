"""Shared fixtures: the repository, the `wmido` binary the Python results are
compared with, and a comparison of output folders."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
ARM2D = REPO / "models" / "arm2d"


def _binary():
    env = os.environ.get("WMIDO_BIN")
    if env:
        return Path(env).resolve()
    roots = [Path(os.environ["CARGO_TARGET_DIR"])] if os.environ.get("CARGO_TARGET_DIR") else []
    roots.append(REPO / "target")
    for root in roots:
        for profile in ("debug", "release"):
            p = root / profile / "wmido"
            if p.is_file():
                return p
    return None


@pytest.fixture(scope="session")
def wmido_bin():
    """The `wmido` binary ($WMIDO_BIN, else the cargo target folder's):
    needed under CI=true, else a test without it is skipped, saying why."""
    p = _binary()
    if p is None or not p.is_file():
        if os.environ.get("CI") == "true":
            pytest.fail("no wmido binary (set WMIDO_BIN or run cargo build)")
        pytest.skip("no wmido binary (set WMIDO_BIN or run cargo build)")
    return p


def run_cli(wmido_bin, *args):
    """`wmido ARGS`, checked."""
    r = subprocess.run([str(wmido_bin), *map(str, args)], capture_output=True, text=True)
    assert r.returncode == 0, f"wmido {' '.join(map(str, args))}: {r.returncode}\n{r.stderr}"
    return r


def folder(path):
    """A run's folder as {file: bytes}, summary.json without its wall-time
    lines (wall_seconds, realtime_factor: the only lines that differ between
    two runs)."""
    files = {}
    for p in sorted(Path(path).iterdir()):
        b = p.read_bytes()
        if p.name == "summary.json":
            b = b"\n".join(
                l for l in b.split(b"\n") if b"wall_seconds" not in l and b"realtime_factor" not in l
            )
        files[p.name] = b
    return files


def assert_same_folders(a, b):
    fa, fb = folder(a), folder(b)
    assert sorted(fa) == sorted(fb)
    for name in fa:
        assert fa[name] == fb[name], f"{name} differs between {a} and {b}"
