"""The plant link's ends in Python: the kernel's transports, with frames as :mod:`.frames` records.

A link joins one controller and one plant (the plant server, :mod:`.plant_server`, or a user's driver):
sensor frames one way, command frames the other (:mod:`.frames`). Its transports are the kernel's
(``src/cpp/nnsmc/realtime/plant_link.hpp``), named by an address:

* ``shm:NAME``: POSIX shared memory ``/dev/shm/NAME``, created by the plant's end and removed when it
  closes; a name left by a plant server that died (``kill -9``) is taken over by the next one, a name
  a live server holds is refused;
* ``udp:PORT`` (the plant on PORT, the controller on PORT + 1) or ``udp:PLANT_PORT:CONTROLLER_PORT``,
  on 127.0.0.1;
* in-process, :class:`InProcessLink`, both ends in one process (tests, single-process loops).

A read gives the newest frame written since the last read, waiting at most ``timeout`` [s] (0 polls,
a negative one waits without bound), with the GIL released while it waits; a frame written over
before it was read is lost, and the sequence numbers show the gap. Bytes that are not a frame are
refused and counted (:attr:`ControllerLink.counters`), never handed on.
"""

from __future__ import annotations

from typing import Any

from nnsmc_pin.exceptions import LinkError
from nnsmc_pin.realtime.frames import (
    CommandFrame,
    SensorFrame,
    decode_command,
    decode_sensor,
    encode_command,
    encode_sensor,
)
from nnsmc_pin.simulation.compiled_kernel import _IMPORT_ERROR, _core


def _kernel() -> Any:
    if _core is None:
        raise LinkError(
            f"The plant link needs the compiled kernel, which does not import: {_IMPORT_ERROR}."
        )
    return _core


def _opened(opener: str, address: str) -> Any:
    if not isinstance(address, str) or not address.startswith(("shm:", "udp:")):
        raise LinkError(
            f"link address {address!r} is neither shm:NAME nor udp:PORT (or "
            "udp:PLANT_PORT:CONTROLLER_PORT); give e.g. --link shm:nnsmc or --link udp:47000"
        )
    try:
        return getattr(_kernel(), opener)(address)
    except ConnectionError as e:  # the kernel's LinkError, in its words
        raise LinkError(str(e)) from e


class ControllerLink:
    """The controller's end of a link: sensor frames in, command frames out."""

    def __init__(self, end: Any, keep: Any = None):
        """Wrap a kernel end (:func:`controller_link` opens one); ``keep`` is what it belongs to."""
        self.end, self._keep = end, keep

    def read_sensor(self, timeout: float) -> SensorFrame | None:
        """The newest sensor frame within ``timeout`` [s], or None (none came, or refused bytes)."""
        data = self.end.read_sensor(timeout)
        return None if data is None else decode_sensor(data)

    def write_command(self, frame: CommandFrame) -> bool:
        """Send ``frame``; False if the transport did not take it (counted)."""
        return bool(self.end.write_command(encode_command(frame)))

    @property
    def counters(self) -> Any:
        """The end's ``LinkCounters``: sent, send_failures, received, refused, timeouts."""
        return self.end.counters


class PlantLink:
    """The plant's end of a link: command frames in, sensor frames out."""

    def __init__(self, end: Any, keep: Any = None):
        """Wrap a kernel end (:func:`plant_link` opens one); ``keep`` is what it belongs to."""
        self.end, self._keep = end, keep

    def read_command(self, timeout: float) -> CommandFrame | None:
        """The newest command frame within ``timeout`` [s], or None (none came, or refused bytes)."""
        data = self.end.read_command(timeout)
        return None if data is None else decode_command(data)

    def write_sensor(self, frame: SensorFrame) -> bool:
        """Send ``frame``; False if the transport did not take it (counted)."""
        return bool(self.end.write_sensor(encode_sensor(frame)))

    @property
    def counters(self) -> Any:
        """The end's ``LinkCounters``: sent, send_failures, received, refused, timeouts."""
        return self.end.counters


def plant_link(address: str) -> PlantLink:
    """The plant's end of ``address`` (``shm:NAME``, ``udp:PORT``); closes when dropped.

    Raises:
        LinkError: A bad address, a name a live server holds, a port in use (the message says which).
    """
    return PlantLink(_opened("open_plant_end", address))


def controller_link(address: str) -> ControllerLink:
    """The controller's end of ``address``; a shared-memory one needs its plant server started.

    Raises:
        LinkError: A bad address, no plant server at the name, a port in use.
    """
    return ControllerLink(_opened("open_controller_end", address))


class InProcessLink:
    """Both ends of a link in one process: :attr:`controller` and :attr:`plant`."""

    def __init__(self) -> None:
        """Make the two slots, one per direction."""
        self.kernel = _kernel().InProcessLink()
        self.controller = ControllerLink(self.kernel.controller, self)
        self.plant = PlantLink(self.kernel.plant, self)
