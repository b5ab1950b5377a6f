"""Headless Chromium (Debian ``chromium`` + ``chromium-driver``) driven by selenium: to check a
meshcat page from the page itself and from its pixels.

The flags are the ones that work on this machine (``../shared/notes/meshcat-headless.md``):
software WebGL through SwiftShader (``--enable-unsafe-swiftshader``; ``--use-gl=...`` breaks it),
no background connections (a dead proxy), a fixed window size.

:func:`unavailable_reason` says why a browser check cannot run here (tests skip with it);
:class:`Browser` opens a page, waits until meshcat's scene holds the expected objects, lists
them (:meth:`Browser.objects`) and takes a screenshot (:meth:`Browser.screenshot`, an
(h, w, 3) uint8 RGB array).
"""

from __future__ import annotations

import io
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from hiro.errors import HiroError

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"

FLAGS = (
    "--headless", "--no-sandbox", "--disable-quic", "--no-first-run", "--disable-gpu-sandbox",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--enable-unsafe-swiftshader", "--proxy-server=http://127.0.0.1:9", "--hide-scrollbars",
    "--disable-dev-shm-usage",
)

#: JavaScript: every Mesh in meshcat's scene as its slash-joined path of parent names (meshcat
#: names each path element's group after it) and its material colour 0xRRGGBB.
_LIST_OBJECTS = """
const out = [];
viewer.scene.traverse(o => {
  if (o.isMesh || o.isLine || o.isPoints) {
    const names = [];
    for (let p = o.parent; p; p = p.parent) { if (p.name) names.unshift(p.name); }
    out.push([names.join('/'), o.material && o.material.color ? o.material.color.getHex() : -1,
              o.material ? o.material.opacity : 1]);
  }
});
return out;
"""


class BrowserError(HiroError):
    """Chromium or ChromeDriver failed, or the page did not become ready in time."""


def unavailable_reason() -> str | None:
    """None when headless Chromium can be driven here, else one line saying why not."""
    for exe, pkg in ((CHROMIUM, "chromium"), (CHROMEDRIVER, "chromium-driver")):
        if not (os.path.exists(exe) or shutil.which(os.path.basename(exe))):
            return f"{exe} not installed (Debian package {pkg}; `make browser` installs it as root)"
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "selenium is not installed (pip install '.[test]')"
    return None


class Browser:
    """One headless Chromium page of ``size`` = (width, height) px (screenshots are that size),
    closed by :meth:`close`."""

    def __init__(self, size: tuple[int, int] = (800, 600)):
        reason = unavailable_reason()
        if reason:
            raise BrowserError(reason)
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service

        self._profile = tempfile.mkdtemp(prefix="hiro-chromium-")
        opts = webdriver.ChromeOptions()
        opts.binary_location = shutil.which("chromium") or CHROMIUM
        for f in FLAGS:
            opts.add_argument(f)
        opts.add_argument(f"--window-size={size[0]},{size[1]}")
        opts.add_argument(f"--user-data-dir={self._profile}")
        service = Service(shutil.which("chromedriver") or CHROMEDRIVER)
        try:
            self.driver = webdriver.Chrome(service=service, options=opts)
        except Exception as exc:  # selenium raises many kinds; keep one line
            shutil.rmtree(self._profile, ignore_errors=True)
            raise BrowserError(f"chromium did not start: {str(exc).splitlines()[0]}") from None
        self.driver.set_page_load_timeout(60)
        try:  # the page itself exactly ``size`` (the window size includes the browser's frame)
            self.driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", {
                "width": int(size[0]), "height": int(size[1]), "deviceScaleFactor": 1, "mobile": False})
        except Exception:  # not a Chromium driver: keep the window size
            pass

    def open(self, url_or_file: str | Path) -> None:
        s = str(url_or_file)
        if "://" not in s:
            s = Path(s).resolve().as_uri()
        self.driver.get(s)

    def objects(self) -> list[tuple[str, int, float]]:
        """``(path, colour 0xRRGGBB, opacity)`` of every drawn object in the page's meshcat scene."""
        return [(p, int(c), float(o)) for p, c, o in self.driver.execute_script(_LIST_OBJECTS)]

    def wait_for(self, predicate, timeout: float = 30.0) -> list[tuple[str, int, float]]:
        """Poll :meth:`objects` until ``predicate(objects)`` is true; returns them. Raises
        :class:`BrowserError` with what was there after ``timeout`` [s]."""
        t_end = time.monotonic() + timeout
        objs: list = []
        while True:
            try:
                objs = self.objects()
            except Exception:  # page or viewer not ready yet
                objs = []
            if objs and predicate(objs):
                return objs
            if time.monotonic() > t_end:
                raise BrowserError(f"meshcat scene not ready after {timeout} s ({len(objs)} objects)")
            time.sleep(0.25)

    def run(self, script: str, *args):
        """Run JavaScript in the page (``arguments[i]`` are ``args``); returns its result."""
        return self.driver.execute_script(script, *args)

    def screenshot(self, settle: float = 1.0) -> np.ndarray:
        """(h, w, 3) uint8 RGB screenshot, after ``settle`` [s] for the renderer to draw."""
        from PIL import Image

        time.sleep(settle)
        png = self.driver.get_screenshot_as_png()
        return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))

    def close(self) -> None:
        try:
            self.driver.quit()
        finally:
            shutil.rmtree(self._profile, ignore_errors=True)

    def __enter__(self) -> "Browser":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
