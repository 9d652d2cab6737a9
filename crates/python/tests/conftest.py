"""Shared fixtures: the repository's paths and a short paper scenario."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
SCENARIOS = ROOT / "crates" / "sim" / "scenarios"
PAPER = SCENARIOS / "paper.toml"
ROBOTS = ROOT / "crates" / "robot-dynamics" / "robots"


def write_scenario(tmp_path: Path, name: str, body: str) -> Path:
    """A scenario file that extends the shipped paper.toml (absolute path)."""
    path = tmp_path / name
    path.write_text(f'extends = "{PAPER.as_posix()}"\n{body}')
    return path


@pytest.fixture
def paper() -> Path:
    return PAPER


@pytest.fixture
def short_paper(tmp_path: Path) -> Path:
    """paper.toml cut to 1 s."""
    return write_scenario(tmp_path, "short.toml", "duration = 1.0\n")


@pytest.fixture
def panda_urdf() -> Path:
    return ROBOTS / "panda.urdf"


@pytest.fixture
def panda_scenario() -> Path:
    return SCENARIOS / "panda.toml"
