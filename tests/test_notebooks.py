"""Every notebook runs top to bottom from a clean kernel and shows what its text says it shows."""

from __future__ import annotations

import json
import math
import os
import re
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

from nnsmc_pin.model import appendix_a

nbclient = pytest.importorskip("nbclient")
nbformat = pytest.importorskip("nbformat")

NOTEBOOKS = sorted((Path(__file__).parents[1] / "notebooks").glob("*.ipynb"))
pytestmark = pytest.mark.notebook

# ipykernel's own backend, named so that an MPLBACKEND set outside cannot replace it: figures then
# arrive as image/png outputs, which the checks count.
INLINE_BACKEND = "module://matplotlib_inline.backend_inline"


def test_there_are_seven_numbered_notebooks():
    assert [path.name[:3] for path in NOTEBOOKS] == ["01_", "02_", "03_", "04_", "05_", "06_", "07_"]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda path: path.stem)
def test_notebook_is_committed_without_outputs(path):
    for cell in json.loads(path.read_text())["cells"]:
        if cell["cell_type"] == "code":
            assert cell["outputs"] == [] and cell["execution_count"] is None, path.name


def cell_with(notebook, snippet: str):
    """The one code cell whose source contains ``snippet``."""
    cells = [cell for cell in notebook.cells if cell.cell_type == "code" and snippet in cell.source]
    assert len(cells) == 1, f"{len(cells)} code cells contain {snippet!r}"
    return cells[0]


def printed(cell) -> str:
    """What a cell printed to stdout."""
    return "".join(
        out.text for out in cell.outputs if out.output_type == "stream" and out.name == "stdout"
    )


def figure_count(notebook) -> int:
    return sum(
        "image/png" in out.get("data", {})
        for cell in notebook.cells
        if cell.cell_type == "code"
        for out in cell.outputs
    )


def check_model_consistency(notebook):
    checks = printed(cell_with(notebook, "model_checks(")).splitlines()
    assert len(checks) >= 7, checks
    assert all(line.startswith("ok ") for line in checks), "\n".join(checks)
    errata = printed(cell_with(notebook, "appendix_a.ERRATA")).count("corrected:")
    assert errata == len(appendix_a.ERRATA), f"{errata} errata printed"
    # Each erratum the notebook evaluates is a real error: printed and true differ by O(1).
    gaps = re.findall(
        r"max \|printed - true\| = ([0-9.]+)", printed(cell_with(notebook, "printed_value"))
    )
    assert gaps and all(float(gap) > 0.1 for gap in gaps), gaps
    match = re.search(r"max cond\(M\) = ([0-9.e+]+)", printed(cell_with(notebook, "condition_numbers(")))
    assert match and 1.0 < float(match[1]) < 1e6, match
    assert "stroke" in printed(cell_with(notebook, "HydraulicCylinder.from_params"))
    assert figure_count(notebook) == 2


def check_paper_simulation(notebook):
    assert figure_count(notebook) == 5, "Figures 5, 6-8 (positions and errors), 9 and 10"
    rows = re.findall(
        r"^(\w+)\s+(\d)\s+(\w+)\s+([0-9.]+)\s+([0-9.]+)$",
        printed(cell_with(notebook, "metrics_rows(")),
        re.MULTILINE,
    )
    rmse = {(name, int(joint), window): float(value) for name, joint, window, value, _ in rows}
    assert len(rmse) == 4 * 3 * 3, "pd, pdg, smc, nnsmc x 3 joints x whole, before, after"
    for joint in (1, 2, 3):
        after = {name: rmse[(name, joint, "after")] for name in ("pd", "smc", "nnsmc")}
        assert after["nnsmc"] < after["smc"] < after["pd"], f"joint {joint} RMSE after [deg]: {after}"


def check_meshcat(notebook):
    match = re.search(
        r"([0-9.]+) MB of self-contained HTML", printed(cell_with(notebook, "animation_html("))
    )
    assert match and 0.1 < float(match[1]) < 20.0, match
    frame = cell_with(notebook, "<iframe")
    assert any("<iframe" in out.get("data", {}).get("text/html", "") for out in frame.outputs)


def check_other_robots(notebook):
    assert figure_count(notebook) == 2
    text = printed(cell_with(notebook, 'row.window == "after"'))
    for robot, nv in (("ur5", 6), ("panda", 7)):
        block = text.split(f"{robot}\n", 1)[1]
        rmse = {
            (name, int(joint)): float(value)
            for name, joint, value in re.findall(
                r"^  (\w+)\s+joint (\d): +([0-9.]+)$", block, re.MULTILINE
            )[: 3 * nv]
        }
        assert len(rmse) == 3 * nv, f"{robot}: pdg, smc, nnsmc x {nv} joints"
        assert all(rmse[("smc", j)] < rmse[("pdg", j)] for j in range(1, nv + 1)), (robot, rmse)
        worst = {name: max(rmse[(name, j)] for j in range(1, nv + 1)) for name in ("smc", "nnsmc")}
        assert worst["nnsmc"] < worst["smc"], (robot, worst)
        assert all(math.isfinite(value) for value in rmse.values())


def check_interactive_tuning(notebook):
    widget = cell_with(notebook, "widgets.VBox")
    assert any(
        "application/vnd.jupyter.widget-view+json" in out.get("data", {}) for out in widget.outputs
    )
    assert printed(cell_with(notebook, "dashboard.runs == 2")).startswith("2 runs, ")


def check_hydraulic_bench(notebook):
    assert figure_count(notebook) == 4, "tracking, hydraulics, torque-loop step and frequency responses"
    agree = re.search(
        r"max \|q_native - q_python\| = ([0-9.e+-]+) rad",
        printed(cell_with(notebook, 'engine="python"')),
    )
    assert agree and float(agree.group(1)) < 1e-9, "the kernel's bench is the Python one"
    rmse = re.findall(
        r"^joint (\d): RMSE ([0-9.]+) deg$",
        printed(cell_with(notebook, "duration=2.0")),
        re.MULTILINE,
    )
    assert [joint for joint, _ in rmse] == ["1", "2", "3"], rmse
    # Before the payload SMC tracks the bench to hundredths of a degree (0.03-0.05 deg measured).
    assert all(0.0 < float(value) < 0.5 for _, value in rmse), rmse
    torque = re.findall(
        r"max +([0-9.]+) N m, RMS\(tau - tau_cmd\) +([0-9.]+) N m, valve saturated ([0-9.]+) %",
        printed(cell_with(notebook, "valve_saturated")),
    )
    assert len(torque) == 3, torque
    # The 20 Hz inner loop lags the command, but delivers it: the RMS gap is a fraction of the peak.
    assert all(0.0 < float(gap) < 0.3 * float(peak) for peak, gap, _ in torque), torque
    assert all(float(share) == 0.0 for *_, share in torque), "SMC saturates no valve (README)"
    bandwidth = re.findall(
        r"bandwidth ([0-9.]+) Hz \(design ([0-9.]+) Hz\)",
        printed(cell_with(notebook, "step_bandwidth(")),
    )
    assert len(bandwidth) == 3, bandwidth
    # As tests/test_hydraulics.py: the spool's lag slows the first-order design by < 20 %.
    assert all(0.8 * float(d) < float(m) <= 1.05 * float(d) for m, d in bandwidth), bandwidth
    after = re.findall(
        r"^ *(\w+) joint (\d): RMSE after the payload +([0-9.]+) deg$",
        printed(cell_with(notebook, "RMSE after the payload")),
        re.MULTILINE,
    )
    scores = {(name, int(joint)): float(value) for name, joint, value in after}
    assert len(scores) == 9, after
    # README: SMC beats PD+G on every joint after the payload; NNSMC beats SMC on joint 2 only.
    assert all(scores["smc", j] < scores["pdg", j] for j in (1, 2, 3)), scores
    assert [scores["nnsmc", j] < scores["smc", j] for j in (1, 2, 3)] == [False, True, False], scores
    response = re.findall(
        r"([0-9.]+) Hz: gain ([0-9.]+), phase +(-?[0-9.]+) deg",
        printed(cell_with(notebook, "sine_response(")),
    )
    gains = [float(gain) for _, gain, _ in response]
    phases = [float(phase) for *_, phase in response]
    assert len(gains) == 6 and gains == sorted(gains, reverse=True), response
    assert gains[0] > 0.95 and gains[2] > 1 / 2**0.5 > gains[4], response  # -3 dB between 20 and 50 Hz
    assert phases == sorted(phases, reverse=True), response


def check_identification(notebook):
    assert figure_count(notebook) == 1, "the held-out torques"
    fits = dict(
        re.findall(
            r"^ *(\w+): base-parameter error ([0-9.e+-]+), physically consistent: (?:True|False),",
            printed(cell_with(notebook, "base-parameter error")),
            re.MULTILINE,
        )
    )
    assert sorted(fits) == ["log_cholesky", "wls"], fits
    assert all(1e-6 < float(error) < 0.05 for error in fits.values()), fits
    fitted = printed(cell_with(notebook, "base-parameter error"))
    assert re.search(r"log_cholesky: .*physically consistent: True", fitted), fitted
    report = printed(cell_with(notebook, "report.lines()"))
    assert re.search(r"not identified at this noise .*joint1\.viscous$", report, re.MULTILINE), report
    written = printed(cell_with(notebook, "write_urdf("))
    gaps = re.findall(r"identified [MCG]: ([0-9.e+-]+)$", written, re.MULTILINE)
    assert len(gaps) == 3 and all(float(gap) <= 1e-12 for gap in gaps), written
    assert "NOT consistent" not in written, written
    rows = re.findall(
        r"^\| `paper-exp` \| `(\w+)` \| ([^|]+) \| [^|]+ \| ([0-9.]+) / ([0-9.]+) / ([0-9.]+) \|",
        printed(cell_with(notebook, "compare_nominals(")),
        re.MULTILINE,
    )
    ratios = {(law, nominal.strip()): [float(x) for x in joints] for law, nominal, *joints in rows}
    assert len(ratios) == 5 * 4, sorted(ratios)
    # Issue 27: SMC and PD+G with the identified nominal within 2 % of the true model's RMSE.
    for law in ("smc", "pdg"):
        identified = ratios[law, "identified"]
        assert all(abs(r - 1.0) <= 0.02 for r in identified), (law, identified)
        assert ratios[law, "true"] == [1.0, 1.0, 1.0]


CHECKS: dict[str, Callable[[object], None]] = {
    "01_model_consistency": check_model_consistency,
    "02_paper_simulation": check_paper_simulation,
    "03_meshcat": check_meshcat,
    "04_other_robots": check_other_robots,
    "05_interactive_tuning": check_interactive_tuning,
    "06_hydraulic_bench": check_hydraulic_bench,
    "07_identification": check_identification,
}


def test_every_notebook_has_its_checks():
    assert sorted(CHECKS) == [path.stem for path in NOTEBOOKS]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda path: path.stem)
def test_notebook_runs_and_shows_its_results(path, tmp_path, monkeypatch):
    # The kernel must be this interpreter, whatever `python` is first on PATH.
    monkeypatch.setenv("PATH", os.path.dirname(sys.executable) + os.pathsep + os.environ["PATH"])
    monkeypatch.setenv("MPLBACKEND", INLINE_BACKEND)
    notebook = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(
        notebook, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    client.execute()  # raises CellExecutionError on the first failing cell
    CHECKS[path.stem](notebook)
