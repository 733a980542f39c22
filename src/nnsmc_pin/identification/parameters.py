"""The parameters being identified: per body Pinocchio's ten dynamic parameters, per joint friction.

The definitions are the model layer's (:mod:`nnsmc_pin.model.inertial_parameters`, so that a
scenario's ``[nominal] model`` file is read beneath this layer); this module is their place in the
identification package.
"""

from nnsmc_pin.model.inertial_parameters import (
    BODY_PARAMETER_NAMES,
    CONSISTENCY_TOLERANCE,
    FRICTION_PARAMETER_NAMES,
    PARAMETERS_PER_BODY,
    BodyConsistency,
    ConsistencyReport,
    FrictionParameters,
    InertialParameters,
    consistency,
    pseudo_inertia,
)

__all__ = [
    "BODY_PARAMETER_NAMES",
    "CONSISTENCY_TOLERANCE",
    "FRICTION_PARAMETER_NAMES",
    "PARAMETERS_PER_BODY",
    "BodyConsistency",
    "ConsistencyReport",
    "FrictionParameters",
    "InertialParameters",
    "consistency",
    "pseudo_inertia",
]
