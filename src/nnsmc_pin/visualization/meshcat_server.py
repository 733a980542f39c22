"""meshcat, imported on demand, and a meshcat server of our own that dies with its parent.

The server binds to 127.0.0.1 only (meshcat's default, which this module never changes). The one
:func:`local_viewer` starts is a child that dies with its parent, even after ``kill -9``.
"""

from __future__ import annotations

import atexit
import contextlib
import io
import signal
import subprocess
import sys
import threading

from nnsmc_pin.exceptions import ModelLoadError
from nnsmc_pin.processes import die_with_parent


def import_meshcat():  # type: ignore[no-untyped-def]
    """The ``meshcat`` package and Pinocchio's ``MeshcatVisualizer``; without them, how to install."""
    try:
        import meshcat
        import meshcat.animation
        import meshcat.geometry
        from pinocchio.visualize import MeshcatVisualizer
    except ImportError as e:
        raise ModelLoadError(
            "Visualization needs meshcat: install it with `pip install 'nnsmc-pin[viz]'`."
        ) from e
    return meshcat, MeshcatVisualizer


def local_viewer(meshcat):  # type: ignore[no-untyped-def]
    """A ``meshcat.Visualizer`` on a server process of our own, stopped with this process.

    meshcat's own ``Visualizer()`` starts its server in a new session with nothing tying it to its
    parent, so a ``kill -9`` of the parent leaves it running. Ours is sent SIGTERM when the parent
    exits (Linux's parent-death signal) and is stopped at the interpreter's exit.
    """
    from meshcat.servers.zmqserver import match_zmq_url

    server = subprocess.Popen(
        [sys.executable, "-u", "-m", "meshcat.servers.zmqserver"],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
        start_new_session=True,  # Ctrl-C is the parent's; it stops the server at exit
        preexec_fn=lambda: die_with_parent(signal.SIGTERM),
    )
    atexit.register(_stop, server)
    for line in server.stdout:  # type: ignore[union-attr]
        if "zmq_url" in line:
            # the rest of its output is drained, so that the server never blocks on a full pipe
            threading.Thread(target=server.stdout.read, daemon=True).start()  # type: ignore[union-attr]
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL
                return meshcat.Visualizer(zmq_url=match_zmq_url(line.strip()))
    _stop(server)
    raise ModelLoadError(f"The meshcat server exited at start (code {server.returncode}).")


def _stop(server: subprocess.Popen) -> None:  # type: ignore[type-arg]
    if server.poll() is None:
        server.kill()
        server.wait()
