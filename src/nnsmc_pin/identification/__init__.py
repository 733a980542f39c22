"""Identification: the nominal model from measurements (issue 27).

Excitation (:mod:`.excitation`), data in (:mod:`.data`), the regressor (:mod:`.regressor`), base
parameters (:mod:`.base_parameters`), estimators (:mod:`.estimators`), identifiability
(:mod:`.identifiability`), the whole fit (:mod:`.identify`) and model out (:mod:`.model_out`).
A layer after ``metrics`` and before ``studies``; the parameters and the nominal model file are
model-level (:mod:`nnsmc_pin.model.inertial_parameters`, :mod:`nnsmc_pin.model.nominal_file`).
"""

from nnsmc_pin.exceptions import IdentificationError
from nnsmc_pin.identification.base_parameters import BaseParameters
from nnsmc_pin.identification.data import (
    COLUMNS,
    IdentificationData,
    from_result,
    load_csv,
    load_log,
)
from nnsmc_pin.identification.estimators import (
    Estimate,
    least_squares,
    log_cholesky,
    pseudo_inertia_lmi,
    weighted_least_squares,
)
from nnsmc_pin.identification.excitation import ExcitationLimits, FourierExcitation
from nnsmc_pin.identification.excitation_design import ExcitationDesign, design_excitation
from nnsmc_pin.identification.excitation_scenario import (
    closed_loop_check,
    sampled_gain,
    write_excitation_scenario,
)
from nnsmc_pin.identification.filtering import prepare
from nnsmc_pin.identification.identifiability import IdentifiabilityReport
from nnsmc_pin.identification.identify import ESTIMATORS, Identification, identify, predict
from nnsmc_pin.identification.model_out import read_nominal, write_nominal, write_urdf
from nnsmc_pin.identification.parameters import (
    ConsistencyReport,
    FrictionParameters,
    InertialParameters,
    consistency,
)
from nnsmc_pin.identification.regressor import COULOMB_SMOOTHING, regressor

__all__ = [
    "BaseParameters",
    "COLUMNS",
    "COULOMB_SMOOTHING",
    "ConsistencyReport",
    "ESTIMATORS",
    "Estimate",
    "ExcitationDesign",
    "ExcitationLimits",
    "FourierExcitation",
    "FrictionParameters",
    "IdentifiabilityReport",
    "Identification",
    "IdentificationData",
    "IdentificationError",
    "InertialParameters",
    "closed_loop_check",
    "consistency",
    "design_excitation",
    "from_result",
    "identify",
    "least_squares",
    "load_csv",
    "load_log",
    "log_cholesky",
    "predict",
    "prepare",
    "pseudo_inertia_lmi",
    "read_nominal",
    "regressor",
    "sampled_gain",
    "weighted_least_squares",
    "write_excitation_scenario",
    "write_nominal",
    "write_urdf",
]
