"""Shared fixtures of shri's Python tests.

The Rust reference for the bit-for-bit comparisons is the `shri` command
line (the same Rust API behind a process): the path in `SHRI_CLI`, else
the workspace's `target/{debug,release}/{shri,shri-cli}`. Without one the
comparisons are skipped, saying why — unless `SHRI_CLI` is set (as
`cargo xtask python` and CI set it), when a missing binary fails them.
"""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]
ROBOTS = ROOT / "crates" / "dynamics" / "robots"
SCENARIOS = ROOT / "scenarios"


def _find_cli():
    env = os.environ.get("SHRI_CLI")
    if env:
        return pathlib.Path(env), True
    for profile in ("debug", "release"):
        for name in ("shri-cli", "shri"):
            p = ROOT / "target" / profile / name
            if p.is_file():
                return p, False
    return None, False


@pytest.fixture(scope="session")
def root():
    return ROOT


@pytest.fixture(scope="session")
def shri_cli():
    """A callable running the shri command line: `shri_cli(*args)`."""
    path, required = _find_cli()
    if path is None or not path.is_file():
        if required:
            pytest.fail(f"SHRI_CLI={path} does not exist")
        pytest.skip(
            "no shri binary (set SHRI_CLI, or build one: cargo build -p shri)"
        )

    def run(*args, cwd=ROOT):
        out = subprocess.run(
            [str(path), *map(str, args)], cwd=cwd, capture_output=True, text=True
        )
        if out.returncode != 0:
            raise AssertionError(
                f"shri {' '.join(map(str, args))} failed ({out.returncode}):\n{out.stderr}"
            )
        return out.stdout

    return run
