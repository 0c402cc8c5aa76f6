"""The README's Python examples and the example script run."""

import os
import pathlib
import re
import subprocess
import sys

HERE = pathlib.Path(__file__).resolve().parent
CRATE = HERE.parent


def test_the_readme_examples_run(tmp_path, monkeypatch):
    text = (CRATE / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks, "the README has no ```python example"
    monkeypatch.chdir(CRATE.parents[1])  # the repository root, as the README says
    for block in blocks:
        exec(compile(block, "README.md", "exec"), {})


def test_the_example_script_runs(tmp_path):
    out = subprocess.run(
        [sys.executable, str(CRATE / "examples" / "quickstart.py"), "--seconds", "0.3",
         "--plot", str(tmp_path / "run.png")],
        capture_output=True, text=True, env={**os.environ, "MPLBACKEND": "Agg"},
    )
    assert out.returncode == 0, out.stderr
    assert "gravity torques" in out.stdout and "Run('ch6'" in out.stdout
