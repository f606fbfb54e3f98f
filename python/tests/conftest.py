# Shared fixtures: the ftstune executable and source tree (set by ctest; defaults for a
# manual `PYTHONPATH=build/python /usr/bin/python3 -m pytest python/tests` from the source tree).
import os
import subprocess
from pathlib import Path

import pytest

SOURCE = Path(os.environ.get("FTSTUNE_SOURCE_DIR", Path(__file__).resolve().parents[2]))
EXE = Path(os.environ.get("FTSTUNE_EXE", SOURCE / "build" / "ftstune"))


@pytest.fixture
def src(monkeypatch):
    """Runs the test from the source tree, so problem names (source) match the CLI's."""
    monkeypatch.chdir(SOURCE)
    return SOURCE


def cli(*args, check=True):
    """Runs the ftstune executable from the source tree; returns the CompletedProcess."""
    r = subprocess.run([str(EXE), *map(str, args)], cwd=SOURCE, capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError(f"ftstune {' '.join(map(str, args))} exited {r.returncode}: {r.stderr}")
    return r
