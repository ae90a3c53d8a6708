"""The example docs/python.md shows (python/examples/slam_oracle.py) runs and reports a small ATE."""
import re
import subprocess
import sys

from conftest import SOURCE_DIR


def test_example_runs(tmp_path, synth_sequence):
    example = SOURCE_DIR / "python" / "examples" / "slam_oracle.py"
    assert example.name in (SOURCE_DIR / "docs" / "python.md").read_text()
    done = subprocess.run([sys.executable, str(example), str(synth_sequence), str(tmp_path / "out")],
                          cwd=SOURCE_DIR, capture_output=True, text=True, check=True)
    match = re.search(r"(\d+) frames, (\d+) keyframes, (\d+) points, ATE ([0-9.]+) m", done.stdout)
    assert match, done.stdout + done.stderr
    assert int(match[1]) == 30 and float(match[4]) < 0.01
    assert (tmp_path / "out" / "trajectory.txt").exists()
