"""Render an HTML page in headless Chromium and inspect the picture (for the tests and the figures)."""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.exceptions import ChromiumNotFoundError, FigureError

CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--use-gl=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--hide-scrollbars",
)
"""Flags with which headless Chromium renders WebGL through SwiftShader on a machine with no GPU."""


def find_chromium() -> str | None:
    """Path of a Chromium executable, or None."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


def screenshot(
    html: str | os.PathLike[str],
    png: str | os.PathLike[str],
    virtual_time_ms: int = 2000,
    size: tuple[int, int] = (800, 600),
    timeout: float = 120.0,
) -> Path:
    """Take a screenshot of a local HTML file after ``virtual_time_ms`` of page time.

    Raises:
        ChromiumNotFoundError: No Chromium is installed (Debian: ``apt-get install chromium``).
        FigureError: Chromium failed, timed out or wrote no picture.
    """
    png = Path(png).resolve()
    _run_chromium(Path(html).resolve().as_uri(), f"--screenshot={png}", virtual_time_ms, size, timeout)
    if not png.is_file():
        raise _no_picture(html, png)
    return png


class RenderedPage(NamedTuple):
    """What headless Chromium made of a page: its picture, its DOM after the scripts ran, its console."""

    png: Path
    dom: str
    console: list[str]
    """Every console message and uncaught error, one line each (Chromium logs them all at one level)."""


def render_page(
    page: str | os.PathLike[str],
    png: str | os.PathLike[str],
    virtual_time_ms: int = 3000,
    size: tuple[int, int] = (1280, 1600),
    timeout: float = 120.0,
) -> RenderedPage:
    """Load a local HTML file (or an ``http://`` URL): its screenshot, its DOM and its console.

    Two runs of Chromium, one for the picture and one for the DOM (``--dump-dom``), each logging the
    page's console to standard error.

    Raises:
        ChromiumNotFoundError: No Chromium is installed (Debian: ``apt-get install chromium``).
        FigureError: Chromium failed, timed out or wrote no picture.
    """
    url = str(page) if str(page).startswith("http") else Path(page).resolve().as_uri()
    png = Path(png).resolve()
    console: list[str] = []
    outputs = []
    for mode in (f"--screenshot={png}", "--dump-dom"):
        completed = _run_chromium(
            url, mode, virtual_time_ms, size, timeout, "--enable-logging=stderr", "--v=0"
        )
        outputs.append(completed.stdout)
        console += [
            line.split("] ", 1)[-1]
            for line in completed.stderr.splitlines()
            if ":CONSOLE" in line and line.split("] ", 1)[-1] not in console
        ]
    if not png.is_file():
        raise _no_picture(url, png)
    return RenderedPage(png, outputs[1], console)


def _run_chromium(
    url: str,
    mode: str,
    virtual_time_ms: int,
    size: tuple[int, int],
    timeout: float,
    *flags: str,
) -> subprocess.CompletedProcess[str]:
    """One headless Chromium on ``url`` in a fresh profile, doing ``mode`` (``--screenshot=...``).

    Raises:
        ChromiumNotFoundError: No Chromium is installed.
        FigureError: Chromium exited with an error, or did not finish within ``timeout``.
    """
    chromium = find_chromium()
    if chromium is None:
        raise ChromiumNotFoundError(
            "No Chromium found (chromium, chromium-browser or google-chrome on the PATH): install "
            "it, e.g. `apt-get install chromium`."
        )
    with tempfile.TemporaryDirectory() as profile:
        command = [
            chromium,
            *CHROMIUM_FLAGS,
            *flags,
            f"--user-data-dir={profile}",
            f"--window-size={size[0]},{size[1]}",
            f"--virtual-time-budget={virtual_time_ms}",
            mode,
            url,
        ]
        try:
            completed = subprocess.run(command, capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired as e:
            raise FigureError(
                f"Chromium ({chromium}) did not render {url} within {timeout:g} s: a page that "
                "loads slowly needs a larger timeout, a machine under load fewer other jobs."
            ) from e
    if completed.returncode != 0:
        raise FigureError(
            f"Chromium ({chromium}) failed with exit code {completed.returncode} on {url}: "
            f"{_last_lines(completed.stderr)} Its whole output: `{chromium} --headless {mode} {url}`."
        )
    return completed


def _last_lines(text: str, count: int = 3) -> str:
    """The last ``count`` non-empty lines of Chromium's standard error, joined on one line."""
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    return " | ".join(lines[-count:]) or "(nothing on standard error)."


def _no_picture(page: object, png: Path) -> FigureError:
    return FigureError(
        f"Chromium exited without error but wrote no picture of {page} to {png}: check that the "
        "folder is writable and that the page loads in a browser."
    )


def read_png(path: str | os.PathLike[str]) -> NDArray[np.uint8]:
    """An RGB image as an array. Shape (height, width, 3)."""
    from PIL import Image

    with Image.open(path) as image:
        return np.asarray(image.convert("RGB"))


def color_fraction(
    image: NDArray[np.uint8],
    rgb: tuple[float, float, float],
    hue_tol: float = 0.04,
    min_saturation: float = 0.35,
) -> float:
    """Fraction of pixels whose hue is within ``hue_tol`` of ``rgb``'s and that are saturated.

    Shading changes a surface's brightness but hardly its hue, so this finds a colored object
    under any lighting, and never the white-grey background or the grid.
    """
    from matplotlib.colors import rgb_to_hsv

    target_hue = rgb_to_hsv(rgb)[0]
    hue, saturation, value = rgb_to_hsv(image.reshape(-1, 3) / 255.0).T
    distance = np.abs((hue - target_hue + 0.5) % 1.0 - 0.5)
    return float(np.mean((distance < hue_tol) & (saturation > min_saturation) & (value > 0.15)))
