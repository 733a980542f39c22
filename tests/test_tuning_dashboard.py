"""The interactive tuning dashboard of notebook 05: its knobs and its runs."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from nnsmc_pin import load_scenario
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.plotting.tuning import TuningDashboard
from nnsmc_pin.studies.tuning import TuningKnobs, tuning_run


@pytest.mark.parametrize("field", ["gain_rate_scale", "payload_mass", "slope_dead_zone_counts"])
def test_knobs_reject_negative_or_non_numbers(field):
    with pytest.raises(ConfigurationError, match=field):
        TuningKnobs(**{field: -1.0})
    with pytest.raises(ConfigurationError, match=field):
        TuningKnobs(**{field: "2"})


def test_a_run_takes_the_payload_and_the_rates_of_the_knobs(close_figures):
    scenario = replace(load_scenario("paper-sim"), duration=22.0)
    light = tuning_run(TuningKnobs(payload_mass=0.5), scenario)
    assert set(light.payload_mass) == {0.0, 0.5}
    frozen = tuning_run(TuningKnobs(slope_rate_scale=0.0, gain_rate_scale=0.0), scenario)
    for name in ("lambda1", "k1", "k3"):
        assert np.all(frozen.gains[name] == frozen.gains[name][0]), name
    dashboard = TuningDashboard(scenario)
    dashboard.update(TuningKnobs())
    assert dashboard.runs == 1 and "RMSE after the payload" in dashboard.axes[0].get_title()
    png = dashboard.png()  # what the notebook's Image widget shows
    assert png.startswith(b"\x89PNG\r\n\x1a\n") and len(png) > 10_000
    with pytest.raises(ConfigurationError, match="method"):
        tuning_run(TuningKnobs(), scenario, method="euler")
