"""The figure processes of ``compare``: shares, the drawing, and failures reported in one line."""

from __future__ import annotations

import numpy as np
import pytest

from nnsmc_pin import load_scenario
from nnsmc_pin.commands.figure_workers import FIGURE_COST, FigureWorkers, figure_share
from nnsmc_pin.exceptions import FigureError
from nnsmc_pin.studies import run_comparison

EXPECTED = [
    "fig05_payload.png",
    "fig06-08_tracking.png",
    "fig06-08_errors.png",
    "fig09_gains.png",
    "fig10_slopes.png",
]


@pytest.mark.parametrize("count", [1, 2, 3, 7])
@pytest.mark.parametrize("names", [list(FIGURE_COST), list(FIGURE_COST)[:3], ["fig09_gains"]])
def test_every_figure_goes_to_exactly_one_worker(names, count):
    shares = [figure_share(names, index, count) for index in range(count)]
    assert sorted(name for share in shares for name in share) == sorted(names)
    for share in shares:
        assert share == [name for name in names if name in share], "each share keeps the order"
    loads = [sum(FIGURE_COST[name] for name in share) for share in shares]
    assert max(loads) - min(loads) <= max(FIGURE_COST[name] for name in names)


def test_every_figure_the_plotting_layer_draws_has_a_cost(saved):
    from dataclasses import replace

    from nnsmc_pin.plotting.figures import paper_figures
    from nnsmc_pin.simulation.result import SimulationResult

    results = {name: SimulationResult.load_npz(path) for name, path in saved.items()}
    pressure = np.zeros_like(results["pd"].q)
    results["pd"] = replace(results["pd"], signals={"p_a": pressure, "p_b": pressure})
    assert list(paper_figures(results)) == list(FIGURE_COST), "every figure, in the command's order"


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    folder = tmp_path_factory.mktemp("runs")
    results = run_comparison(load_scenario("paper-exp"), ["pd", "nnsmc"], duration=0.05)
    return {name: result.save_npz(folder / f"{name}.npz") for name, result in results.items()}


@pytest.mark.parametrize("processes", [0, 1, 2])
def test_the_workers_draw_every_figure_once_in_order(tmp_path, saved, processes, close_figures):
    with FigureWorkers(processes) as workers:
        assert workers.processes == processes
        workers.draw(saved, tmp_path)
        paths = workers.wait()
    assert [path.name for path in paths] == EXPECTED
    assert sorted(path.name for path in tmp_path.iterdir()) == sorted(EXPECTED)
    for path in paths:
        assert path.parent == tmp_path.resolve() or path.parent == tmp_path
        assert path.read_bytes()[:4] == b"\x89PNG", path


def test_a_worker_failure_is_one_line_naming_the_file(tmp_path, saved):
    broken = tmp_path / "broken.npz"
    broken.write_bytes(b"not an npz")
    with FigureWorkers(1) as workers:
        workers.draw({**saved, "pd": broken}, tmp_path / "figures")
        with pytest.raises(FigureError, match="broken.npz") as info:
            workers.wait()
    assert "\n" not in str(info.value)
    assert isinstance(info.value, RuntimeError)


def test_workers_left_without_results_stop_and_draw_nothing(tmp_path):
    with FigureWorkers(2) as workers:
        started = list(workers._workers)
        assert [worker.poll() for worker in started] == [None, None], "they wait for results"
    assert all(worker.poll() is not None for worker in started)
    assert not list(tmp_path.iterdir())
