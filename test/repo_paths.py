"""Where the tests find the repository and the shared inputs."""
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"
SCENARIOS = SHARED / "scenarios"
TARGETS = SHARED / "targets"
CONFIG = REPO / "config"
TEST = REPO / "test"
