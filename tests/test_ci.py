"""`make test`'s browser step: a failed Chromium install fails under CI=true and is a printed skip
reason otherwise; the lint step is part of `make test`."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def _fake_path(tmp_path, uid: str, apt_ok: bool) -> str:
    """A PATH with no chromium, an `id` that answers ``uid`` and an apt-get that succeeds or fails."""
    bin_ = tmp_path / "bin"
    bin_.mkdir()
    for tool in ("bash", "sh", "mktemp", "tail", "rm", "cat"):
        exe = shutil.which(tool)
        if exe:
            (bin_ / tool).symlink_to(exe)
    (bin_ / "id").write_text(f"#!/bin/sh\necho {uid}\n")
    (bin_ / "apt-get").write_text("#!/bin/sh\necho 'E: Unable to locate package chromium' >&2\nexit 100\n"
                                  if not apt_ok else "#!/bin/sh\nexit 0\n")
    for f in ("id", "apt-get"):
        (bin_ / f).chmod(0o755)
    return str(bin_)


def _make_browser(path: str, ci: str | None):
    env = {k: v for k, v in os.environ.items() if k != "CI"}
    env["PATH"] = path
    if ci is not None:
        env["CI"] = ci
    return subprocess.run([shutil.which("make"), "-s", "-C", str(REPO), "browser"], capture_output=True, text=True,
                          env=env, timeout=60)


pytestmark = pytest.mark.skipif(shutil.which("make") is None, reason="make is not installed")


@pytest.mark.parametrize("uid, apt_ok, why", [("1000", True, "not root"), ("0", False, "apt-get install chromium")])
def test_failed_browser_install_fails_under_ci(tmp_path, uid, apt_ok, why):
    r = _make_browser(_fake_path(tmp_path, uid, apt_ok), "true")
    assert r.returncode != 0, r.stdout + r.stderr
    assert why in r.stderr and "CI=true" in r.stderr


def test_failed_browser_install_is_a_reason_without_ci(tmp_path):
    r = _make_browser(_fake_path(tmp_path, "1000", True), None)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "not root" in r.stderr and "will be skipped" in r.stdout


def test_browser_tests_fail_instead_of_skipping_under_ci(tmp_path):
    """With CI=true and no browser, the viewer's browser test module errors (a failure of the
    suite), it does not skip."""
    import sys

    code = ("import hiro.viewer.browser as b; b.CHROMIUM = '/nonexistent/chromium-absent'; "
            "import pytest, sys; sys.exit(pytest.main(['-q', '-p', 'no:cacheprovider', sys.argv[1]]))")
    env = dict(os.environ, CI="true")
    r = subprocess.run([sys.executable, "-c", code, str(REPO / "tests" / "test_viewer_browser.py")],
                       capture_output=True, text=True, env=env, timeout=120, cwd=tmp_path)
    assert r.returncode != 0 and "CI=true but the viewer browser tests cannot run" in r.stdout, r.stdout[-2000:]
    env.pop("CI")
    r = subprocess.run([sys.executable, "-c", code, str(REPO / "tests" / "test_viewer_browser.py")],
                       capture_output=True, text=True, env=env, timeout=120, cwd=tmp_path)
    assert r.returncode == 0 and "skipped" in r.stdout, r.stdout[-2000:]


def test_make_test_runs_the_linter_first():
    r = subprocess.run([shutil.which("make"), "-n", "-C", str(REPO), "test"], capture_output=True, text=True, timeout=60)
    lines = [x for x in r.stdout.splitlines() if "ruff" in x or "pytest" in x]
    assert len(lines) == 2 and "ruff check" in lines[0] and "pytest" in lines[1], r.stdout
