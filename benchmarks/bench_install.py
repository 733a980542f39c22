"""What `pip install .` costs a new user: wall time, CPU, and the build's memory.

Creates a fresh virtual environment, runs the README's `pip install` of a source tree in it (build
isolation, the package's own build requirements), and samples every process of the install's tree
from /proc every 50 ms: the largest resident set of one process (the compiler's) and the largest sum
over the tree (the whole build, pip and its build environment included). The targets of issue 24
are 2 min of wall time on an idle 2-core machine, 2 GB for one process and 3 GB for the build.

    python benchmarks/bench_install.py                 # this checkout
    python benchmarks/bench_install.py --against REF   # and a git revision of it, side by side

With --against, REF's tree (git archive) is installed first, the same way, and the figures are
printed with their ratios to it. The machine's load during the runs is printed too: the figures
are only comparable between runs at a similar load.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
import venv
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGE = os.sysconf("SC_PAGE_SIZE")


@dataclass(frozen=True)
class Footprint:
    """One install's figures."""

    wall: float  # s
    cpu: float  # s, user + system of every process of the tree
    largest_process: float  # bytes
    largest_tree: float  # bytes
    load: float  # 1-minute load average at the end


def _descendants(root: int) -> list[int]:
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat", encoding="ascii", errors="replace") as f:
                parent = int(f.read().rsplit(")", 1)[1].split()[1])
        except (OSError, IndexError, ValueError):
            continue
        children.setdefault(parent, []).append(int(entry))
    found, todo = [], [root]
    while todo:
        pid = todo.pop()
        found.append(pid)
        todo.extend(children.get(pid, []))
    return found


def _resident(pid: int) -> int:
    try:
        with open(f"/proc/{pid}/statm", encoding="ascii") as f:
            return int(f.read().split()[1]) * PAGE
    except (OSError, IndexError, ValueError):
        return 0


def install(source: Path, workdir: Path) -> tuple[float, int, int]:
    """Install ``source`` into a new venv under ``workdir`` as the README does.

    Returns the wall time [s], the largest process and the largest tree [bytes].
    """
    start = time.perf_counter()  # the venv's creation is the user's too, as it is the CPU's
    env_dir = workdir / "venv"
    venv.create(env_dir, with_pip=True)
    # The user's environment, less settings that would change the build (pip's download cache stays).
    environment = {k: v for k, v in os.environ.items() if not k.startswith(("PIP_", "CMAKE_"))}
    log = (workdir / "pip.log").open("w+b")  # a file, not a pipe: a failed build's log fills a pipe
    process = subprocess.Popen(
        [str(env_dir / "bin" / "pip"), "install", "--quiet", str(source)],
        env=environment,
        stdout=log,
        stderr=subprocess.STDOUT,
    )
    largest_process = largest_tree = 0
    while process.poll() is None:
        sizes = [_resident(pid) for pid in _descendants(process.pid)]
        largest_process = max(largest_process, max(sizes, default=0))
        largest_tree = max(largest_tree, sum(sizes))
        time.sleep(0.05)
    wall = time.perf_counter() - start
    log.seek(0)
    output = log.read().decode(errors="replace")
    log.close()
    if process.returncode != 0:
        raise SystemExit(f"pip install {source} failed ({process.returncode}):\n{output[-3000:]}")
    return wall, largest_process, largest_tree


def _revision_tree(revision: str, workdir: Path) -> Path:
    archive = workdir / "tree.tar"
    subprocess.run(["git", "-C", str(ROOT), "archive", "-o", str(archive), revision], check=True)
    tree = workdir / "tree"
    tree.mkdir()
    subprocess.run(["tar", "-x", "-f", str(archive), "-C", str(tree)], check=True)
    return tree


def _measure(source: Path) -> Footprint:
    with tempfile.TemporaryDirectory(prefix="nnsmc-install-") as scratch:
        before = os.times()
        wall, largest_process, largest_tree = install(source, Path(scratch))
        after = os.times()
        cpu = (after.children_user - before.children_user) + (
            after.children_system - before.children_system
        )
        return Footprint(wall, cpu, float(largest_process), float(largest_tree), os.getloadavg()[0])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--against", metavar="REF", help="a git revision to install first, as the baseline"
    )
    args = parser.parse_args(argv)
    print(f"load before: {os.getloadavg()[0]:.2f}, cores: {os.cpu_count()}", flush=True)
    rows: list[tuple[str, Footprint]] = []
    if args.against:
        with tempfile.TemporaryDirectory(prefix="nnsmc-revision-") as scratch:
            rows.append((args.against, _measure(_revision_tree(args.against, Path(scratch)))))
    rows.append(("this checkout", _measure(ROOT)))
    gb = 1e9
    print(f"{'tree':<16}{'wall[s]':>9}{'cpu[s]':>9}{'process[GB]':>13}{'build[GB]':>11}{'load':>7}")
    for name, f in rows:
        memory = f"{f.largest_process / gb:13.2f}{f.largest_tree / gb:11.2f}"
        print(f"{name:<16}{f.wall:9.1f}{f.cpu:9.1f}{memory}{f.load:7.2f}")
    if len(rows) == 2:
        (_, base), (_, new) = rows
        print(
            f"ratios to {args.against}: wall {new.wall / base.wall:.2f}, cpu {new.cpu / base.cpu:.2f}, "
            f"process {new.largest_process / base.largest_process:.2f}, "
            f"build {new.largest_tree / base.largest_tree:.2f}"
        )
    print("targets (issue 24, idle 2-core machine): wall <= 120 s, process <= 2 GB, build <= 3 GB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
