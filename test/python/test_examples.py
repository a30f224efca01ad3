"""The two examples run (python/examples), as a user runs them after sourcing install/setup.sh."""
import os
import subprocess
import sys

import pytest

EXAMPLES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python", "examples")


def run(name, *args):
    return subprocess.run([sys.executable, os.path.join(EXAMPLES, name)] + list(args), check=True,
                          capture_output=True, text=True).stdout


def test_fly_experiment1(tmp_path):
    out = run("fly_experiment1.py", "--out", str(tmp_path))
    assert "through the gap at" in out and "contacts 0, separations 0" in out
    png = tmp_path / "python_experiment1.png"
    assert png.stat().st_size > 20000 and (tmp_path / "summary.json").exists()


def test_evaluate_policy():
    pytest.importorskip("gymnasium")
    out = run("evaluate_policy.py", "--episodes", "4", "--first-seed", "11")
    assert "evaluate_policy: 4/4 episodes" in out
    assert "success rate" in out and "contacts 0, separations 0" in out
