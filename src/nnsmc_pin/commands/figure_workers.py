"""The figures of ``compare``, drawn by other processes while the command goes on.

Outside the simulation, matplotlib is most of what a compare costs: its import (about 0.4 s) and
its fixed cost per figure (0.1-0.3 s each). :class:`FigureWorkers` starts its processes before
the simulation, so that they import matplotlib while it runs (it leaves a core free for most of
its time), then hands them the saved ``NAME.npz`` files; they draw their shares of the figures
while the command computes and prints the metrics.

A worker reads one JSON line on its standard input, ``{"results": {NAME: PATH}, "out": FOLDER,
"adaptive": NAME, "share": [INDEX, COUNT]}``, and answers with one line on its standard output,
``{"written": [FILE, ...]}`` or ``{"error": MESSAGE}``. It exits at the end of its input, so that
it never outlives the command for long, even one killed with SIGKILL.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import IO, cast

from nnsmc_pin.exceptions import FigureError

FIGURE_COST = {
    "fig05_payload": 1,
    "fig06-08_tracking": 3,
    "fig06-08_errors": 4,
    "fig09_gains": 3,
    "fig10_slopes": 4,
    "hydraulics": 4,
}
"""Relative drawing time of each figure (fig05 about 0.07 s), to share them out evenly; the
figures are listed in the order the command names them."""

BARE_PACKAGES = (
    "import os, sys, types\n"
    "root = {root!r}\n"
    "bare = ('nnsmc_pin', 'nnsmc_pin.simulation', 'nnsmc_pin.plant', 'nnsmc_pin.plant.hydraulics')\n"
    "for name in bare:\n"
    "    package = types.ModuleType(name)\n"
    "    package.__path__ = [os.path.join(root, *name.split('.'))]\n"
    "    sys.modules[name] = package\n"
)
"""The start of a worker's program: the package from ``root`` (where the command found it), but
without the ``__init__`` of ``nnsmc_pin``, ``nnsmc_pin.simulation``, ``nnsmc_pin.plant`` and
``nnsmc_pin.plant.hydraulics``. Those import the whole core (Pinocchio, the kernel, every
controller: 0.3 s of CPU, a third of a worker's start), and drawing needs only
:mod:`nnsmc_pin.plotting`, :mod:`nnsmc_pin.simulation.result` and the bench's capacity
(:mod:`nnsmc_pin.plant.hydraulics.capacity`, numpy only); so they are registered as bare
packages, whose modules are found in their folders as usual."""

_WORKER = BARE_PACKAGES + "from nnsmc_pin.commands.figure_workers import serve\nsys.exit(serve())\n"


def figure_share(names: Sequence[str], index: int, count: int) -> list[str]:
    """The figures of ``names`` that worker ``index`` of ``count`` draws, in the order of ``names``.

    The costliest figure goes to the least loaded worker first; every worker computes the same
    shares from the same names, so no figure is drawn twice or left out.
    """
    loads = [0] * count
    owner: dict[str, int] = {}
    for name in sorted(names, key=lambda name: -FIGURE_COST[name]):
        worker = loads.index(min(loads))
        owner[name] = worker
        loads[worker] += FIGURE_COST[name]
    return [name for name in names if owner[name] == index]


def default_processes() -> int:
    """Figure processes to start: two where there are two cores or more, else one.

    Two halve the drawing after the simulation; each costs about 0.9 s of CPU to start (it
    imports the package and matplotlib), which the simulation's free core absorbs.
    """
    return min(2, os.cpu_count() or 1)


class FigureWorkers:
    """Processes that draw the paper's figures from saved results, started ahead of the results.

    Use as a context manager around the simulation; on leaving it, workers still running are
    stopped (an error or Ctrl-C in the command).

    Args:
        processes: Worker processes; :func:`default_processes` by default. With 0, or where a
            process cannot be started, :meth:`draw` draws in this process.
    """

    def __init__(self, processes: int | None = None) -> None:
        count = default_processes() if processes is None else processes
        self._workers: list[subprocess.Popen[str]] = []
        self._local: tuple[dict[str, Path], Path, str] | None = None
        try:
            for _ in range(count):
                self._workers.append(self._start())
        except OSError:  # no interpreter to start (an embedded Python): draw here instead
            self.close()
            self._workers = []

    @staticmethod
    def _start() -> subprocess.Popen[str]:
        root = str(Path(__file__).resolve().parents[2])  # the folder that holds nnsmc_pin/
        return subprocess.Popen(
            # -P: the working folder does not go on the path, so a file there cannot shadow a module.
            [sys.executable, "-P", "-c", _WORKER.format(root=root)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            # Its own session: Ctrl-C in the terminal reaches the command alone, which reports it
            # in one line and stops the workers.
            start_new_session=True,
        )

    @property
    def processes(self) -> int:
        """Worker processes running or done (0 when the figures are drawn in this process)."""
        return len(self._workers)

    def draw(self, files: Mapping[str, Path], out: Path, adaptive: str = "nnsmc") -> None:
        """Hand the saved results to the workers, which start drawing; returns at once.

        Args:
            files: The ``.npz`` file of each run, by controller name, as
                :meth:`~nnsmc_pin.simulation.result.SimulationResult.save_npz` wrote them.
            out: Folder of the PNG files.
            adaptive: The controller whose adapted gains Figures 9-10 show.
        """
        if not self._workers:
            self._local = ({name: Path(path) for name, path in files.items()}, out, adaptive)
            return
        results = {name: str(Path(path).resolve()) for name, path in files.items()}
        for index, worker in enumerate(self._workers):
            request = {
                "results": results,
                "out": str(Path(out).resolve()),
                "adaptive": adaptive,
                "share": [index, len(self._workers)],
            }
            stdin = cast(IO[str], worker.stdin)
            try:
                stdin.write(json.dumps(request) + "\n")
                stdin.close()
            except BrokenPipeError:  # it exited already; wait() reports it
                pass

    def wait(self) -> list[Path]:
        """Wait for the figures of :meth:`draw`; returns the paths written, in the figures' order.

        Raises:
            FigureError: A worker failed or exited without answering; the message says why.
        """
        if not self._workers:
            if self._local is None:
                return []
            files, out, adaptive = self._local
            return draw_figures(files, out, adaptive, (0, 1))
        written: dict[str, Path] = {}
        for worker in self._workers:
            answer = cast(IO[str], worker.stdout).read()  # to its end: the last line answers
            code = worker.wait()
            try:
                reply = json.loads(answer.strip().rsplit("\n", 1)[-1])
            except ValueError:
                raise FigureError(
                    f"A figure process exited with code {code} without drawing its figures; run "
                    "the command again, or draw them with nnsmc_pin.plotting.save_paper_figures."
                ) from None
            if "error" in reply:
                raise FigureError(f"Drawing the figures failed: {reply['error']}")
            written.update((path.stem, path) for path in map(Path, reply["written"]))
        order = list(FIGURE_COST)
        return [written[name] for name in sorted(written, key=order.index)]

    def close(self) -> None:
        """Stop the workers that are still running."""
        for worker in self._workers:
            if worker.poll() is None:
                worker.kill()
            worker.wait()
            for stream in (worker.stdin, worker.stdout):
                if stream is not None:
                    stream.close()

    def __enter__(self) -> FigureWorkers:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()


def draw_figures(
    files: Mapping[str, Path], out: Path, adaptive: str, share: Sequence[int]
) -> list[Path]:
    """Load the results of ``files`` and draw share ``share`` = (index, count) of their figures."""
    from nnsmc_pin.plotting.figures import paper_figures, save_paper_figures
    from nnsmc_pin.simulation.result import SimulationResult

    results = {name: SimulationResult.load_npz(path) for name, path in files.items()}
    names = figure_share(list(paper_figures(results, adaptive)), *share)
    return save_paper_figures(results, out, adaptive, names) if names else []


def serve() -> int:
    """A worker's life: import matplotlib, read one request, draw, answer. Returns the exit code."""
    import matplotlib

    matplotlib.use("Agg")  # files only, whatever MPLBACKEND says
    import nnsmc_pin.plotting.figures  # noqa: F401  # imported now, while the command simulates

    line = sys.stdin.readline()
    if not line:  # the command ended before its figures: an error, or Ctrl-C
        return 0
    request = json.loads(line)
    try:
        files = {name: Path(path) for name, path in request["results"].items()}
        paths = draw_figures(files, Path(request["out"]), request["adaptive"], request["share"])
        reply: dict[str, object] = {"written": [str(path) for path in paths]}
    except Exception as e:  # any failure goes back to the command, which reports it in one line
        reply = {"error": f"{type(e).__name__}: {' '.join(str(e).split())}"}
    print(json.dumps(reply), flush=True)
    return 0
