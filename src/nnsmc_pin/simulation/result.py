"""The record of one closed-loop run, like python-control's ``TimeResponseData``."""

from __future__ import annotations

import json
import os
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.exceptions import ConfigurationError, OutputPathError, ResultFileError
from nnsmc_pin.validation import numpy_read_reason
from nnsmc_pin.version import __version__
from nnsmc_pin.whole_files import written_whole

Array = NDArray[np.float64]

_SIGNALS = ("t", "q", "v", "q_ref", "v_ref", "tau", "tau_cmd", "payload_mass")
_META = ("controller", "scenario", "dt", "mode", "log_period")


@dataclass
class SimulationResult:
    """Time histories of one simulation, one row per logged sample.

    Samples are taken at the control instants in both modes, every ``log_period`` (a multiple of
    the control period ``dt``). The torque at row ``k`` is the one the controller computed at
    ``t[k]``: held until the next control instant in sampled mode, the control law's value at
    ``t[k]`` in continuous mode. The adapted weights at row ``k`` are the ones that produced it,
    in both modes, so a log replays exactly; the weights before the run are in ``metadata``.

    Attributes:
        t: Time [s]. Shape (T,).
        q: True joint positions [rad]. Shape (T, n).
        v: True joint velocities [rad/s]. Shape (T, n).
        q_ref: Desired positions [rad]. Shape (T, n).
        v_ref: Desired velocities [rad/s]. Shape (T, n).
        tau: Applied joint torques [N m]: the commands after the actuator limits. Shape (T, n).
        tau_cmd: Commanded joint torques [N m], the controller's output. Shape (T, n).
        payload_mass: Payload mass of the plant [kg]. Shape (T,).
        gains: Adapted weights by name (e.g. ``lambda1``, ``k1``), empty for fixed-gain
            controllers. Each shape (T, n).
        controller: Controller name (``pd``, ``pdg``, ``smc``, ``nnsmc``, ...).
        scenario: Scenario name.
        dt: Control period [s], in both modes (the integrator's steps are not logged).
        mode: ``"sampled"`` or ``"continuous"``.
        log_period: Spacing of the logged samples [s].
        q_measured: Positions the controller read [rad], when a measurement model was used.
            Shape (T, n).
        v_measured: Velocities the controller read [rad/s], likewise. Shape (T, n).
        torque_limit: The actuators' torque limits [N m] (inf: none). Shape (n,).
        signals: Extra signals of the plant by name, e.g. the hydraulic plant's ``p_a``, ``p_b``
            [Pa], ``spool`` [-], ``valve_command`` [-], ``valve_saturated`` (0/1). Each (T, n).
        metadata: JSON-ready facts of the run: ``initial_gains`` (the adapted weights before the
            first sample), ``controller`` (its gains, as its ``repr``), ``nominal`` (the model
            error) and anything a caller adds.
        engine: The engine that produced the run, ``"native"`` (the compiled kernel) or
            ``"python"``; ``""`` when unknown (a result built by hand, or a file written before
            engines were recorded).
        build: What produced the run, JSON-ready: ``package`` (the nnsmc-pin version),
            ``pinocchio`` (the kernel's build of it, or pin's for the Python engine) and
            ``compiler`` (the kernel's compiler, or None where unknown) and ``dynamics``
            (``"generated"`` or ``"pinocchio"``); empty when unknown.
        manifest: The entry of the command that saved the run (``command``, ``argv``, ``out``
            and the manifest's fields, see ``nnsmc_pin.outputs``), so that a file found out of
            its folder can be traced; empty for a run saved from the Python API.
    """

    t: Array
    q: Array
    v: Array
    q_ref: Array
    v_ref: Array
    tau: Array
    payload_mass: Array
    gains: dict[str, Array] = field(default_factory=dict)
    controller: str = ""
    scenario: str = ""
    dt: float = 0.0
    mode: str = "sampled"
    log_period: float = 0.0
    q_measured: Array | None = None
    v_measured: Array | None = None
    torque_limit: Array | None = None
    signals: dict[str, Array] = field(default_factory=dict)
    metadata: dict[str, Any] = field(default_factory=dict)
    tau_cmd: Array = None  # type: ignore[assignment]  # ``tau`` when not given (no limits)
    engine: str = ""
    build: dict[str, Any] = field(default_factory=dict)
    manifest: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.tau_cmd is None:
            self.tau_cmd = self.tau

    @property
    def saturation(self) -> Array:
        """Fraction of the logged samples in which each joint's actuator limited it. Shape (n,).

        On the hydraulic plant, where the delivered torque always differs from the command, the
        fraction of samples with the valve command at its limit.
        """
        if "valve_saturated" in self.signals:
            return np.mean(self.signals["valve_saturated"] > 0.0, axis=0)
        return np.mean(self.tau != self.tau_cmd, axis=0)

    @property
    def error(self) -> Array:
        """Tracking error ``e = q - q_d`` [rad], eq. (7). Shape (T, n)."""
        return self.q - self.q_ref

    @property
    def nv(self) -> int:
        """Number of joints."""
        return int(self.q.shape[1])

    @property
    def payload_step_time(self) -> float | None:
        """First time the logged payload mass changes [s], or None if it never does."""
        changes = np.flatnonzero(np.diff(self.payload_mass) != 0.0)
        return float(self.t[changes[0] + 1]) if changes.size else None

    @property
    def payload_settle_time(self) -> float | None:
        """First logged time after the last payload-mass change [s], or None if it never changes.

        The end of a ramp, or a step's time.
        """
        changes = np.flatnonzero(np.diff(self.payload_mass) != 0.0)
        return float(self.t[changes[-1] + 1]) if changes.size else None

    def save_npz(self, path: str | os.PathLike[str], compress: bool = False) -> Path:
        """Write the result to an ``.npz`` file, uncompressed unless ``compress``.

        Keys: ``t, q, v, q_ref, v_ref, tau, payload_mass``, one key per adapted gain (for NNSMC
        ``lambda1, lambda2, k1, k2, k3``), ``q_measured``/``v_measured`` when present, and the
        metadata ``controller, scenario, dt, mode, log_period`` and :attr:`engine` as 0-d arrays,
        ``torque_limit``, :attr:`metadata` as a JSON string under ``metadata``, and :attr:`build`
        as a JSON string under ``build``, whose ``package`` is the nnsmc-pin version that writes
        the file when the result does not carry the one that produced it, and :attr:`manifest`
        as a JSON string under ``manifest`` when it is set. The file is written under a
        temporary name and renamed (:mod:`nnsmc_pin.whole_files`): a failed write leaves no
        truncated file.

        Args:
            path: File to write. ``.npz`` is appended when it is not the suffix, as
                :func:`numpy.savez` does: ``run`` and ``run.v1`` become ``run.npz`` and
                ``run.v1.npz``.
            compress: Deflate the arrays (:func:`numpy.savez_compressed`): about half the size
                for about 20x the time (the 40 s NNSMC run of ``paper-sim``: 12.2 MB in 0.01 s,
                or 5.9 MB in 0.22 s). :meth:`load_npz` reads either.

        Returns:
            The path written, with its ``.npz`` suffix.

        Raises:
            OutputPathError: The path is a folder, its folder does not exist, or it is not
                writable.
        """
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_name(path.name + ".npz")
        reserved: tuple[str, ...] = ("q_measured", "v_measured", "gain_names", "torque_limit")
        reserved += ("metadata", "signal_names", "engine", "build", "manifest")
        reserved += tuple(f"signal_{n}" for n in self.signals)
        clash = set(self.gains) & set(_SIGNALS + _META + reserved)
        if clash:
            raise ConfigurationError(f"Adapted gain names {sorted(clash)} clash with result keys.")
        arrays: dict[str, Any] = {name: getattr(self, name) for name in _SIGNALS}
        arrays.update(self.gains)
        for name in ("q_measured", "v_measured"):
            if getattr(self, name) is not None:
                arrays[name] = getattr(self, name)
        arrays.update({name: np.asarray(getattr(self, name)) for name in _META})
        arrays["gain_names"] = np.asarray(list(self.gains), dtype=str)
        arrays["signal_names"] = np.asarray(list(self.signals), dtype=str)
        arrays.update({f"signal_{name}": value for name, value in self.signals.items()})
        if self.torque_limit is not None:
            arrays["torque_limit"] = self.torque_limit
        arrays["metadata"] = np.asarray(json.dumps(self.metadata))
        arrays["engine"] = np.asarray(self.engine)
        arrays["build"] = np.asarray(json.dumps({"package": package_version(), **self.build}))
        if self.manifest:
            arrays["manifest"] = np.asarray(json.dumps(self.manifest, default=str))
        if path.is_dir():
            raise OutputPathError(
                f"Cannot save the result to {str(path)!r}: it is a folder. Pass a file name."
            )
        try:
            with written_whole(path) as temporary:
                (np.savez_compressed if compress else np.savez)(temporary, **arrays)
        except OSError as e:
            raise OutputPathError(
                f"Cannot save the result to {str(path)!r}: {e.strerror or e}. Create the folder "
                "first, or pass a path you can write to."
            ) from e
        return path

    @classmethod
    def load_npz(cls, path: str | os.PathLike[str]) -> SimulationResult:
        """Read a result written by :meth:`save_npz`, compressed or not.

        Files written before engines were recorded load with ``engine=""`` and an empty ``build``.

        Raises:
            ResultFileError: ``path`` is missing, not an npz archive, cut short, or not a result
                (an array a result has is missing); the message names the file.
        """
        path = Path(path)
        hint = "load a file that SimulationResult.save_npz (or nnsmc-pin compare/simulate) wrote"
        if not path.is_file():
            what = "is a folder" if path.is_dir() else "does not exist"
            raise ResultFileError(f"Cannot read the result {path}: it {what}; {hint}.")
        try:
            return cls._read_npz(path)
        except KeyError as e:  # numpy: "<name> is not a file in the archive"
            name = str(e.args[0]).split(" is not a file")[0]
            raise ResultFileError(
                f"{path} is an npz archive but not a simulation result: it has no {name!r} "
                f"array; {hint}."
            ) from None
        except (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError) as e:
            raise ResultFileError(
                f"{path} is not a readable npz archive ({numpy_read_reason(e)}); it may be cut "
                f"short or another kind of file; {hint}."
            ) from None

    @classmethod
    def _read_npz(cls, path: Path) -> SimulationResult:
        with np.load(path, allow_pickle=False) as data:
            gain_names = [str(name) for name in data["gain_names"]]
            signal_names = [str(n) for n in data["signal_names"]] if "signal_names" in data else []
            return cls(
                **{name: np.array(data[name]) for name in _SIGNALS if name in data},
                gains={name: np.array(data[name]) for name in gain_names},
                controller=str(data["controller"]),
                scenario=str(data["scenario"]),
                dt=float(data["dt"]),
                mode=str(data["mode"]),
                log_period=float(data["log_period"]),
                q_measured=np.array(data["q_measured"]) if "q_measured" in data else None,
                v_measured=np.array(data["v_measured"]) if "v_measured" in data else None,
                torque_limit=np.array(data["torque_limit"]) if "torque_limit" in data else None,
                signals={name: np.array(data[f"signal_{name}"]) for name in signal_names},
                metadata=json.loads(str(data["metadata"])) if "metadata" in data else {},
                engine=str(data["engine"]) if "engine" in data else "",
                build=json.loads(str(data["build"])) if "build" in data else {},
                manifest=json.loads(str(data["manifest"])) if "manifest" in data else {},
            )

    def to_pandas(self) -> Any:
        """A ``pandas.DataFrame`` indexed by time, one column per signal and joint (``q1, q2, ...``).

        Raises:
            ImportError: pandas is not installed (``pip install nnsmc-pin[tables]``).
        """
        try:
            import pandas as pd
        except ImportError as e:
            raise ImportError(
                "SimulationResult.to_pandas needs pandas; install it with "
                "`pip install nnsmc-pin[tables]`."
            ) from e
        columns: dict[str, Array] = {"payload_mass": self.payload_mass}
        signals = {"q": self.q, "v": self.v, "q_ref": self.q_ref, "v_ref": self.v_ref}
        signals.update({"tau": self.tau, "tau_cmd": self.tau_cmd, **self.gains})
        for name, values in signals.items():
            for joint in range(values.shape[1]):
                columns[f"{name}{joint + 1}" if name[-1].isalpha() else f"{name}_{joint + 1}"] = values[
                    :, joint
                ]
        return pd.DataFrame(columns, index=pd.Index(self.t, name="t"))


def record_engine(
    result: SimulationResult,
    engine: str,
    pinocchio: str,
    compiler: str | None = None,
    dynamics: str = "pinocchio",
) -> SimulationResult:
    """``result`` with :attr:`~SimulationResult.engine` and :attr:`~SimulationResult.build` set.

    Args:
        result: A run's result, as an engine assembled it.
        engine: ``"native"`` or ``"python"``.
        pinocchio: The Pinocchio version the engine ran on.
        compiler: The kernel's compiler; None for the Python engine (its compiler is not the
            package's concern).
        dynamics: How the rigid-body terms were evaluated: ``"generated"`` or ``"pinocchio"``.
    """
    result.engine = engine
    result.build = {
        "package": package_version(),
        "pinocchio": pinocchio,
        "compiler": compiler,
        "dynamics": dynamics,
    }
    return result


def package_version() -> str:
    """The version of the installed nnsmc-pin, ``nnsmc_pin.__version__``."""
    return __version__
