"""The figure commands write real pictures (matplotlib, Agg) for feasible and infeasible answers."""
import subprocess
import sys
from pathlib import Path

import pytest
from repo_paths import SCENARIOS

pytest.importorskip("matplotlib")
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("name", ["paper_3r", "caged_base_5r"])
def test_plan_with_plot_writes_a_png(tmp_path, name):
    out = tmp_path / f"{name}.png"
    done = subprocess.run([sys.executable, "-m", "fibration_ros.tools.cli", str(SCENARIOS / f"{name}.yaml"),
                           "--plot", str(out)], capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stderr
    assert out.read_bytes()[:8] == PNG_SIGNATURE and out.stat().st_size > 10_000


def test_figures_command_writes_the_paper_figures(tmp_path):
    done = subprocess.run([sys.executable, "-m", "fibration_ros.tools.plotting", str(tmp_path),
                           str(SCENARIOS / "paper_5r.yaml")], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    written = [Path(line) for line in done.stdout.split()]
    assert len(written) == 2   # the answer and the incremental stages (Fig. 3 and 4)
    for path in written:
        assert path.read_bytes()[:8] == PNG_SIGNATURE
