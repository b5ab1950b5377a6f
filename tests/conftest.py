import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def run_hiro(*args, cwd=None, timeout=600):
    """Run the real console command; returns CompletedProcess (text)."""
    exe = Path(sys.executable).with_name("hiro")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "hiro.cli"]
    return subprocess.run(cmd + [str(a) for a in args], capture_output=True, text=True, cwd=cwd, timeout=timeout)


@pytest.fixture
def hiro_cli():
    return run_hiro
