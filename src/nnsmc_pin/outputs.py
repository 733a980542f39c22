"""Output folders and files of the command line, checked before a run starts.

A command checks where it will write before it simulates anything: that the path is a folder (or
can become one), that it may write there, that the logs of the requested duration fit on the disk
and in memory, and that it would overwrite no other command's results. After the checks, each
command that fills a folder records itself in a small manifest, ``nnsmc-pin.json``::

    {"command": "compare", "controllers": ["pd", "pdg", "smc", "nnsmc"],
     "scenario": "paper-sim", "scenario_source": ".../paper-sim.toml", "duration": 40.0,
     "engine": "auto", "files": ["pd.npz", ...], "nnsmc_pin_version": "0.1.0",
     "argv": ["compare", "--out", "results"]}

A later command refuses the folder when its manifest names another command (for ``simulate``,
also another controller), or, in a folder without a manifest, when a file it would write already
exists; ``--force`` overrides both. The same command run again into its own folder is allowed.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from nnsmc_pin.exceptions import LogSizeError, OutputExistsError, OutputPathError
from nnsmc_pin.machine import physical_memory
from nnsmc_pin.whole_files import write_text_whole

MANIFEST = "nnsmc-pin.json"
"""Name of the manifest a command writes into its output folder."""

BYTES_PER_VALUE = 8
"""Logged values are float64."""

SIGNALS_PER_JOINT = 6
"""Logged arrays of shape (T, n) of every run: ``q, v, q_ref, v_ref, tau, tau_cmd``."""

MAX_GAINS_PER_JOINT = 6
"""Adapted weights logged per joint, at most (NNSMC: ``lambda1, lambda2, k1, k2, k3, lambda_eqv``)."""

MEASURED_PER_JOINT = 2
"""``q_measured, v_measured``, logged when the scenario has an encoder model."""

SCALARS_PER_SAMPLE = 2
"""Logged arrays of shape (T,): ``t, payload_mass``."""


def _gib(size: float) -> str:
    gib = size / 2**30
    return f"{gib:,.0f} GiB" if gib >= 100 else f"{gib:.3g} GiB"


def nearest_existing(path: Path) -> Path:
    """The path itself if it exists, else its closest existing ancestor."""
    path = Path(os.path.abspath(path))
    while not path.exists() and path != path.parent:
        path = path.parent
    return path


def _check_writable_dir(folder: Path, target: Path, flag: str) -> None:
    """Check that files can be created in the existing folder ``folder`` (on the way to ``target``)."""
    if not folder.is_dir():
        raise OutputPathError(
            f"{flag} {str(target)!r}: {str(folder)!r} is a file, not a folder. Pass another {flag} "
            "or move the file away."
        )
    try:
        # os.access is not enough: root passes it everywhere, also where mkdir fails (/proc, /sys).
        if not os.access(folder, os.W_OK | os.X_OK):
            raise PermissionError(13, "Permission denied")
        os.rmdir(tempfile.mkdtemp(prefix=".nnsmc-pin-probe-", dir=folder))
    except OSError as e:
        raise OutputPathError(
            f"{flag} {str(target)!r}: no permission to write in {str(folder)!r} "
            f"({e.strerror or e}). Pass a {flag} in a folder you can write to."
        ) from e


def check_output_dir(path: str | os.PathLike[str], flag: str = "--out") -> Path:
    """Check that ``path`` is a folder, or can be created as one, that we may write into.

    Nothing is created.

    Raises:
        OutputPathError: ``path`` or an ancestor is a file, or the folder is not writable.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise OutputPathError(
            f"{flag} {str(path)!r} is an existing file, but a folder is wanted. Pass another {flag} "
            "or move the file away."
        )
    _check_writable_dir(nearest_existing(path), path, flag)
    return path


def check_output_file(
    path: str | os.PathLike[str], suffixes: Sequence[str], flag: str = "--out"
) -> Path:
    """Check that ``path`` can be written as a file with one of ``suffixes`` (e.g. ``(".html",)``).

    Nothing is created.

    Raises:
        OutputPathError: ``path`` is a folder, has another suffix, or its folder is not writable.
    """
    path = Path(path)
    if path.is_dir():
        raise OutputPathError(
            f"{flag} {str(path)!r} is a folder, but a file is wanted. Pass a file name, e.g. "
            f"{str(path / ('animation' + suffixes[0]))!r}."
        )
    if path.suffix.lower() not in suffixes:
        raise OutputPathError(
            f"{flag} {str(path)!r} must end in {' or '.join(suffixes)}; this command writes only "
            "such files, so that it can never overwrite results of another kind."
        )
    _check_writable_dir(nearest_existing(path.parent), path, flag)
    return path


def estimate_log_bytes(
    duration: float, log_period: float, joints: int, arrays_per_joint: int, runs: int = 1
) -> int:
    """Estimated size of the logs of ``runs`` runs [bytes], as float64 arrays in memory.

    Args:
        duration: Simulated time [s].
        log_period: Spacing of the logged samples [s].
        joints: Joints of the robot.
        arrays_per_joint: Logged arrays of shape (T, joints) per run, e.g. ``SIGNALS_PER_JOINT``.
        runs: Runs held at once (controllers compared, runs of a batch).

    Returns:
        ``samples x (arrays_per_joint x joints + 2) x 8 x runs``; an ``.npz`` is no larger.
    """
    samples = int(duration / log_period) + 1
    return samples * (arrays_per_joint * joints + SCALARS_PER_SAMPLE) * BYTES_PER_VALUE * runs


def check_log_size(estimate: int, what: str, disk: str | os.PathLike[str] | None = None) -> None:
    """Refuse logs that would not fit in memory, or on the disk of ``disk`` when given.

    Args:
        estimate: Estimated size [bytes], see :func:`estimate_log_bytes`.
        what: The run, in words for the message, e.g. ``"4 controllers x 3 joints, 40 s at 1 ms"``.
        disk: Output path whose file system must hold the logs; None to check memory only.

    Raises:
        LogSizeError: The estimate exceeds the physical memory or the free disk space.
    """
    memory = physical_memory()
    if memory is not None and estimate > memory:
        raise LogSizeError(
            f"The logs of {what} would take about {_gib(estimate)}, more than this machine's "
            f"{_gib(memory)} of memory. Shorten --duration or log less often (log_period in the "
            "scenario).",
            estimate,
            memory,
        )
    if disk is not None:
        where = nearest_existing(Path(disk))
        free = shutil.disk_usage(where).free
        if estimate > free:
            raise LogSizeError(
                f"The logs of {what} would take up to {_gib(estimate)}, but only {_gib(free)} are "
                f"free on the disk of {str(where)!r}. Shorten --duration, log less often "
                "(log_period in the scenario), or pass an --out on a larger disk.",
                estimate,
                free,
            )


def read_manifest(folder: Path) -> dict[str, Any] | None:
    """The manifest of ``folder``, None if it has none; ``{}`` if it is unreadable."""
    path = folder / MANIFEST
    if not path.is_file():
        return None
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return manifest if isinstance(manifest, dict) else {}


def _owner(manifest: dict[str, Any]) -> str:
    command = manifest.get("command")
    if not isinstance(command, str):
        return "an unknown command (unreadable manifest)"
    if command == "simulate" and manifest.get("controllers"):
        return f"`nnsmc-pin simulate --controller {manifest['controllers'][0]}`"
    return f"`nnsmc-pin {command}`"


def check_no_overwrite(
    folder: Path,
    command: str,
    files: Iterable[str],
    controllers: Sequence[str] = (),
    force: bool = False,
) -> None:
    """Refuse to write into ``folder`` results that belong to another command.

    Args:
        folder: Output folder (may not exist yet).
        command: The command about to write, e.g. ``"compare"``.
        files: Names of the files it would write into ``folder``.
        controllers: Its controllers; for ``simulate`` they belong to the owner.
        force: Skip the check.

    Raises:
        OutputExistsError: The manifest names another command (or is unreadable), or there is no
            manifest and a file of ``files`` exists.
    """
    if force or not folder.is_dir():
        return
    manifest = read_manifest(folder)
    fix = "Pass another --out, or --force to overwrite."
    if manifest is not None:
        same = manifest.get("command") == command
        if same and command == "simulate":
            same = list(manifest.get("controllers", [])) == list(controllers)
        if not same:
            raise OutputExistsError(
                f"--out {str(folder)!r} holds the results of {_owner(manifest)} ({MANIFEST}); "
                f"`nnsmc-pin {command}` would overwrite them. {fix}"
            )
        return
    clashes = sorted(name for name in set(files) | {MANIFEST} if (folder / name).exists())
    if clashes:
        raise OutputExistsError(
            f"--out {str(folder)!r} already holds {', '.join(clashes)}, not written by "
            f"`nnsmc-pin {command}` (no {MANIFEST}). {fix}"
        )


def remove_previous_outputs(folder: Path, command: str) -> list[str]:
    """Delete the files that ``folder``'s manifest lists for ``command``'s previous run.

    Called by a re-run once its simulation succeeded, before it writes: the folder then holds
    one run's files only (a re-run with fewer controllers leaves no earlier ``nnsmc.npz`` or
    ``fig09``). Only plain file names inside ``folder`` are removed; returns them.
    """
    manifest = read_manifest(folder)
    if not manifest or manifest.get("command") != command:
        return []
    removed = []
    for name in manifest.get("files", []):
        if isinstance(name, str) and name == Path(name).name and name not in ("", ".", ".."):
            target = folder / name
            if target.is_file():
                target.unlink()
                removed.append(name)
    return removed


def write_manifest(folder: Path, command: str, **fields: Any) -> Path:
    """Create ``folder`` and write its manifest atomically; returns the manifest's path."""
    from nnsmc_pin import __version__

    manifest = {"command": command, **fields, "nnsmc_pin_version": __version__}
    path = folder / MANIFEST
    write_text_whole(path, json.dumps(manifest, indent=2, default=str) + "\n")
    return path
