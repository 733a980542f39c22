"""The fixes the engines' messages name, spelled for the command line, a scenario file and Python.

A message reaches a user of any of the three, so its hint names the option, the key and the
argument alike, never one API's spelling alone.
"""

PINOCCHIO_DYNAMICS = (
    'the dynamics "pinocchio" (--dynamics pinocchio; dynamics = "pinocchio" in the scenario or '
    "the call)"
)
"""How to ask for Pinocchio's generic algorithms instead of the generated dynamics."""

PYTHON_ENGINE = 'the engine "python" (--engine python; engine="python" in the call)'
"""How to ask for the Python engine."""
