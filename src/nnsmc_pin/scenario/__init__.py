"""Scenario files: the TOML that describes a closed-loop experiment, its format and its loader.

The layer between the parts (model, plant, controllers) and the engines that run them
(:mod:`nnsmc_pin.simulation`): :func:`load_scenario` reads a bundled scenario by name or a file
of your own into a validated :class:`Scenario`, against the one format of
:mod:`.file_format` (:data:`~.file_format.SCENARIO_SCHEMA`, which the site's file-format reference is
generated from); :mod:`.gain_tables` holds the controllers' gain tables that scenario and sweep
files share, :mod:`.files` where the files are, :mod:`.reference` and :mod:`.bench_table` the
readers of the ``[reference]`` and ``[hydraulics]`` tables.
"""

from nnsmc_pin.scenario.file_format import SCENARIO_SCHEMA, SIMULATION_MODES
from nnsmc_pin.scenario.files import bundled_scenarios
from nnsmc_pin.scenario.scenario import Scenario, load_scenario

__all__ = ["SCENARIO_SCHEMA", "SIMULATION_MODES", "Scenario", "bundled_scenarios", "load_scenario"]
