"""The example docs/python.md shows (python/examples/slam_oracle.py) runs and reports a small ATE; the README's
Python snippet runs."""

import re
import subprocess
import sys

import pytest

from conftest import SOURCE_DIR


def test_example_runs(tmp_path, synth_sequence):
    example = SOURCE_DIR / "python" / "examples" / "slam_oracle.py"
    assert example.name in (SOURCE_DIR / "docs" / "python.md").read_text()
    done = subprocess.run(
        [sys.executable, str(example), str(synth_sequence), str(tmp_path / "out")],
        cwd=SOURCE_DIR,
        capture_output=True,
        text=True,
        check=True,
    )
    match = re.search(r"(\d+) frames, (\d+) keyframes, (\d+) points, ATE ([0-9.]+) m", done.stdout)
    assert match, done.stdout + done.stderr
    assert int(match[1]) == 30 and float(match[4]) < 0.01
    assert (tmp_path / "out" / "trajectory.txt").exists()


def test_readme_python_snippet_runs(trajectories):
    """The README's "Use from Python" snippet (its first python block) runs from the repository root."""
    readme = (SOURCE_DIR / "README.md").read_text()
    if "## Use from Python" not in readme:
        pytest.skip("README.md has no 'Use from Python' section")
    section = readme.split("## Use from Python", 1)[1].split("\n## ", 1)[0]
    block = re.search(r"```python\n(.*?)```", section, re.S)
    assert block, "the 'Use from Python' section has no python block"
    done = subprocess.run([sys.executable, "-c", block[1]], cwd=SOURCE_DIR, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    assert done.stdout.startswith("32 1.10562236"), done.stdout
