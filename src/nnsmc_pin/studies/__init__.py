"""Studies built on the simulation: the paper's comparison and the questions beyond it.

The layer above the simulation, which it uses and never extends: :mod:`.experiment` (a scenario's
controllers run and compared, :func:`run_comparison`), :mod:`.sensitivity_study` (the model and the
finite-difference plant sensitivity scored against the true one), :mod:`.gradient_study` (the
NNSMC's gradient paths), :mod:`.engine_agreement` (the native engine against the Python loop over a
whole run), :mod:`.tuning` (the learning-rate knobs of the interactive notebook) and
:mod:`.limit_cycle` (NNSMC's limit cycle on the bench and the stability limit of K: its detector
:mod:`.oscillation`, :mod:`.stability_limit` and the NNSMC's box :mod:`.gain_box`; the bench read
three ways, :mod:`.sensing`), :mod:`.bench_modes` (the bench's three inner loops), :mod:`.valve_lag`
(valve mode's lag and the gravity feed-forward) and :mod:`.below_atmosphere` (the chambers' time
below atmospheric pressure).
"""

from nnsmc_pin.studies.experiment import controller_options, run_comparison, run_controller
from nnsmc_pin.studies.sensitivity_study import (
    SensitivityComparison,
    SensitivityScore,
    compare_sensitivities,
)

__all__ = [
    "SensitivityComparison",
    "SensitivityScore",
    "compare_sensitivities",
    "controller_options",
    "run_comparison",
    "run_controller",
]
