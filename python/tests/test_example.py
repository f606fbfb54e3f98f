# The example script runs and writes its PNG.
import os
import subprocess
import sys
from pathlib import Path

import ftstune

from conftest import SOURCE


def test_example_writes_png(tmp_path):
    out = tmp_path / "errors.png"
    r = subprocess.run([sys.executable, str(SOURCE / "examples" / "tune_and_plot.py"), "--out", str(out),
                        "--max-evals", "20"], capture_output=True, text=True, cwd=tmp_path,
                       env={**os.environ, "PYTHONPATH": str(Path(ftstune.__file__).resolve().parent)})
    assert r.returncode == 0, r.stderr
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000
    assert "final position error" in r.stdout
