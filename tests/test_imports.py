"""What importing the package, and running ``compare``, import: only what they use.

Each check runs in a fresh interpreter and reads ``sys.modules`` at the end, so that an import
moved back to module level anywhere in the graph fails it.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

HEAVY = ["scipy", "scipy.interpolate", "pandas", "matplotlib", "dask", "distributed", "meshcat"]


def _imported_after(code: str) -> set[str]:
    probe = f"{code}\nimport json, sys\nprint(json.dumps(sorted(sys.modules)))"
    result = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    return set(json.loads(result.stdout.strip().splitlines()[-1]))


@pytest.mark.parametrize("code", ["import nnsmc_pin", "import nnsmc_pin.cli"])
def test_importing_the_package_and_the_cli_imports_no_extra(code):
    imported = _imported_after(code)
    assert [name for name in HEAVY if name in imported] == []


def test_compare_without_a_spline_imports_neither_scipy_nor_matplotlib(tmp_path):
    """The command's own process: the figures are drawn by its figure processes."""
    args = ["compare", "--scenario", "paper-exp", "--duration", "0.05", "--controllers", "pd"]
    args += ["--out", str(tmp_path / "out")]
    code = f"from nnsmc_pin.cli import main\nassert main({args!r}) == 0"
    imported = _imported_after(code)
    assert [name for name in HEAVY if name in imported] == []
    assert (tmp_path / "out" / "fig05_payload.png").is_file()


def test_a_spline_reference_imports_scipy_when_it_is_built():
    """The check above can fail: building a spline does import scipy's interpolation."""
    code = (
        "import nnsmc_pin, sys\n"
        "assert 'scipy.interpolate' not in sys.modules\n"
        "nnsmc_pin.SplineReference.from_waypoints([0.0, 1.0, 2.0], [[0.0], [1.0], [0.0]])"
    )
    assert "scipy.interpolate" in _imported_after(code)


def test_a_figure_process_draws_without_the_core(tmp_path):
    """A figure process imports matplotlib and the plotting layer, not Pinocchio or the kernel."""
    from pathlib import Path

    import nnsmc_pin
    from nnsmc_pin import load_scenario, run_comparison
    from nnsmc_pin.commands.figure_workers import BARE_PACKAGES

    results = run_comparison(load_scenario("paper-exp"), ["nnsmc"], duration=0.05)
    files = {"nnsmc": str(results["nnsmc"].save_npz(tmp_path / "nnsmc.npz"))}
    root = str(Path(nnsmc_pin.__file__).resolve().parents[1])
    code = BARE_PACKAGES.format(root=root) + (
        "from pathlib import Path\n"
        "from nnsmc_pin.commands.figure_workers import draw_figures\n"
        f"paths = draw_figures({files!r}, Path({str(tmp_path)!r}), 'nnsmc', (0, 1))\n"
        "assert [path.name for path in paths][-1] == 'fig10_slopes.png', paths\n"
    )
    imported = _imported_after(code)
    assert "matplotlib" in imported and "nnsmc_pin.plotting.figures" in imported
    assert [name for name in ("pinocchio", "nnsmc_pin._core", "scipy") if name in imported] == []
