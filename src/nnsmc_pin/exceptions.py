"""Exceptions raised by nnsmc-pin.

Every error the library raises on bad input derives from :class:`NnsmcError`. Each one also subclasses
the built-in exception a caller would expect (``ValueError``, ``FileNotFoundError``, ...), so that an
existing ``except ValueError`` keeps working. Messages name the offending value and say how to fix it.
"""

from __future__ import annotations


class NnsmcError(Exception):
    """Base class of every exception raised by nnsmc-pin."""


class ModelLoadError(NnsmcError, ValueError):
    """A robot description could not be loaded (malformed URDF, unknown robot name)."""


class UrdfNotFoundError(ModelLoadError, FileNotFoundError):
    """The URDF file given to :func:`nnsmc_pin.load_robot` does not exist."""


class ModelStructureError(NnsmcError, ValueError):
    """The model does not have the structure a function needs (for example, not 3 joints)."""


class StateError(NnsmcError, ValueError):
    """A joint configuration, velocity or torque has the wrong shape or is not finite."""


class ActuatorRangeError(NnsmcError, ValueError):
    """A joint angle or cylinder position lies outside the hydraulic cylinder's stroke."""


class ConfigurationError(NnsmcError, ValueError):
    """A parameter (gain, time step, mass, scale factor, scenario entry) is invalid."""


class IdentificationError(ConfigurationError):
    """Data that cannot identify a model: too few samples, a rank-deficient regressor, a bad log.

    The message names the file or the quantity, the offending value and what to change.
    """


class KernelUnsupported(ConfigurationError):
    """The compiled kernel does not implement a part of a run, or a field of one.

    ``engine="auto"`` then runs the Python engine; ``engine="native"`` refuses with this message,
    which names the part or the field (:mod:`nnsmc_pin.boundary`).
    """


class GeneratedDynamicsError(ConfigurationError):
    """The generated dynamics of a model cannot be generated, compiled or loaded.

    Where ``dynamics`` is left at its default the native engine then evaluates Pinocchio's
    algorithms, with one warning; ``dynamics="generated"`` refuses with this message.
    """


class StepTooStiffError(ConfigurationError):
    """The hydraulic bench needs more integration steps per control period than it may take.

    Attributes:
        substeps: The steps per control period the bench needs (at least).
        maximum: The most it may take.
        fastest: The fastest mode's ``|lambda|`` [1/s].
        dt: The control period [s].
    """

    def __init__(self, message: str, substeps: int, maximum: int, fastest: float, dt: float):
        super().__init__(message)
        self.substeps, self.maximum, self.fastest, self.dt = substeps, maximum, fastest, dt


class LinkError(NnsmcError, ConnectionError):
    """A plant link cannot be set up: a bad address, a name or port in use, no plant server there."""


class FrameError(NnsmcError, ValueError):
    """Bytes that are not a plant link's frame (size, magic, version, joint count, flags).

    Attributes:
        check: Why the frame was refused, a :class:`~nnsmc_pin.realtime.frames.FrameCheck` name.
    """

    def __init__(self, message: str, check: str):
        super().__init__(message)
        self.check = check


class SimulationDivergedError(NnsmcError, RuntimeError):
    """A closed-loop simulation produced a non-finite or exploding state or torque.

    Attributes:
        time: Simulated time of the first bad sample [s], when known.
        joint: Index of the first offending joint (0-based), when known.
        signal: Which signal left its bound (``"q"``, ``"qdot"``, ``"tau"``), when known.
    """

    def __init__(
        self,
        message: str,
        time: float | None = None,
        joint: int | None = None,
        signal: str | None = None,
    ):
        super().__init__(message)
        self.time, self.joint, self.signal = time, joint, signal


class SchemaError(ConfigurationError):
    """A scenario file, sweep spec or gain table has an unknown, missing or invalid entry.

    Attributes:
        path: The file, when the table came from one.
        line: The 1-based line of the entry in it, when found.
        key: The entry's dotted name, e.g. ``"payload.masses"``.
    """

    def __init__(self, message: str, path: object = None, line: int | None = None, key: str = ""):
        super().__init__(message)
        self.path, self.line, self.key = path, line, key


class ReferenceDataError(ConfigurationError):
    """A reference trajectory's times, samples, coefficients or table file are invalid."""


class ReferenceFileNotFoundError(ReferenceDataError, FileNotFoundError):
    """The table given to :func:`nnsmc_pin.load_reference_table` does not exist."""


class RobotSourceError(ModelLoadError, TypeError):
    """The robot given to :func:`nnsmc_pin.load_robot` is neither a robot name nor a ``.urdf`` path."""


class OutputPathError(NnsmcError, OSError):
    """An output path cannot be written: a file where a folder is wanted, or no permission."""


class OutputExistsError(OutputPathError, FileExistsError):
    """A command would overwrite results it did not write (another command's, or foreign files)."""


class ResultFileError(NnsmcError, ValueError):
    """A file is not a simulation result that :meth:`SimulationResult.save_npz` wrote.

    The message names the file and what is wrong with it: missing, not an npz archive, cut short,
    or an archive without a result's arrays.
    """


class RecordFileError(NnsmcError, ValueError):
    """A file is not a record file that this build reads (``nnsmc_pin.realtime.record_file``).

    The message names the file and what is wrong: missing or unreadable, not a record file, another
    format version or kind, or a struct's field missing or extra (named, with its path in the
    record: a file of another build, to export again).
    """


class LogSizeError(NnsmcError, ValueError):
    """The logs of a requested run would not fit on the disk or in memory.

    Attributes:
        estimate: Estimated size of the logs [bytes].
        available: Free space it was compared with [bytes].
    """

    def __init__(self, message: str, estimate: int, available: int):
        super().__init__(message)
        self.estimate, self.available = estimate, available


class EmptyWindowWarning(UserWarning):
    """A metric window holds too few samples for metrics, which are reported as NaN.

    The rule is :func:`nnsmc_pin.windows.minimum_window_samples`. The message names the run's
    controller, the window, its span and the samples it holds.

    Attributes:
        controller: The run's controller.
        window: The window's name (``whole``, ``before``, ``after`` or a scenario's own).
        reason: The span, the samples it holds and the minimum, in words.
    """

    def __init__(self, controller: str, window: str, reason: str):
        super().__init__(controller, window, reason)  # args that pickle back
        self.controller, self.window, self.reason = controller, window, reason

    def __str__(self) -> str:
        return f"{self.controller}: window {self.window!r} {self.reason}."


class FigureError(NnsmcError, RuntimeError):
    """A figure could not be drawn or rendered; the message names the cause.

    A figure process of ``nnsmc-pin compare`` failed, or headless Chromium (``animate
    --screenshot``, :mod:`nnsmc_pin.visualization.browser`) failed, timed out or wrote no picture.
    """


class ChromiumNotFoundError(FigureError, FileNotFoundError):
    """No headless Chromium is installed (``chromium``, ``chromium-browser`` or ``google-chrome``)."""
