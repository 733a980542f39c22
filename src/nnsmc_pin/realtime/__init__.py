"""Taking a controller out of the simulator: the plant link and the plant server.

:mod:`.frames` is the link's binary frame format in Python, :mod:`.plant_link` its transports (shared
memory, UDP on localhost, in-process), :mod:`.plant_server` a scenario's plant served over a link in
lockstep (bit for bit the simulator's sampled run) or in real time, with a watchdog that ends safe.
"""

from nnsmc_pin.realtime.frames import (
    CommandFlag,
    CommandFrame,
    FrameCheck,
    SensorFlag,
    SensorFrame,
    decode_command,
    decode_sensor,
    encode_command,
    encode_sensor,
)
from nnsmc_pin.realtime.plant_link import (
    ControllerLink,
    InProcessLink,
    PlantLink,
    controller_link,
    plant_link,
)
from nnsmc_pin.realtime.plant_server import (
    PlantServerResult,
    PlantServerSpec,
    ServeEnd,
    ServeMode,
    plant_run,
    serve_plant,
    server_spec,
)

__all__ = [
    "CommandFlag",
    "CommandFrame",
    "ControllerLink",
    "FrameCheck",
    "InProcessLink",
    "PlantLink",
    "PlantServerResult",
    "PlantServerSpec",
    "SensorFlag",
    "SensorFrame",
    "ServeEnd",
    "ServeMode",
    "controller_link",
    "decode_command",
    "decode_sensor",
    "encode_command",
    "encode_sensor",
    "plant_link",
    "plant_run",
    "serve_plant",
    "server_spec",
]
