"""The one NNSMC gradient, eq. (24)-(39), and the dead-zone gate (the kernel's twin: ``adaptation.hpp``).

Notation per joint ``i`` (index dropped): ``e = q - q_d`` (eq. 7), ``s = lambda1 e + lambda2 e'``
(eq. 19), network output ``u = -k1 s - k2 tanh(s) - k3 K_o`` (eq. 22) and cost
``E = 1/2 (q_d - q)^2 = 1/2 e^2`` (eq. 24). With the plant sensitivity ``S = dq/dtau`` and
``dtau/du = 1`` (eq. 23), the true gradients are::

    dE/dk1 = e S (-s)               dE/dlambda1 = e S (du/ds) e
    dE/dk2 = e S (-tanh s)          dE/dlambda2 = e S (du/ds) e'
    dE/dk3 = e S (-K_o)             du/ds = -(k1 + k2 (1 - tanh^2 s))

and gradient *descent* ``w <- w - eta dE/dw`` gives exactly the final laws (35)-(39), except that
(37) drops ``K_o``; we keep it (it is 1 by default, so the two agree). The intermediate eq. (25)-(34)
print ``+ eta dE/dw`` and ``dE/dq = -e``: two sign slips that cancel. We use ``1 - tanh^2 s`` where
eq. (33)-(34) print ``4 e^(-2s) / (1 + e^(-2s))^2``, which overflows for ``s << 0``.

All five gradients are taken at the same (current) weights, a simultaneous step. The law
differentiates the network but does not own it: the network's structure, i.e. its bias input
``K_o`` (eq. 21), is the controller's, and it passes ``K_o`` to every step (``offset_input``),
default :data:`~nnsmc_pin.controllers.table2.TABLE2_OFFSET_INPUT`.

Which path the slope gradients follow (``gradient_path``, :data:`GRADIENT_PATHS`):

- ``"network"`` (the paper's eq. 33-34 and 38-39): through the network output ``u`` only, as in
  Figure 4. The model-based part of the torque is a feed-forward that is not differentiated,
  although it uses the current equivalent slope ``lambda_eqv = lambda1 / lambda2`` (eq. 41).
- ``"full"``: through both paths. The feed-forward ``tau_ff = C^ q_s' + G^ + M^ q_s''`` with
  ``q_s' = q_d' - lambda_eqv e`` and ``q_s'' = q_d'' - lambda_eqv e'`` adds, with
  ``f_i = dtau_ff_i/dlambda_eqv_i = -(C^_ii e_i + M^_ii e_i')`` (the *slope feed-forward*, which
  the controller computes from its nominal model)::

      dE/dlambda1 = e S (du/ds e  + f / lambda2)
      dE/dlambda2 = e S (du/ds e' - f lambda1 / lambda2^2)

  with the same diagonal sensitivity ``S``; the gains ``k`` have no second path. This is the
  gradient of the one-step cost the sensitivity models, ``1/2 (e_i + S_i (tau_i(w) - tau_i(w0)))^2``
  (checked by finite differences in ``tests/test_nnsmc.py``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.controllers.base import libm_tanh
from nnsmc_pin.controllers.sliding_surface import sliding_surface, sliding_surface_gradient
from nnsmc_pin.exceptions import ConfigurationError

Vector = NDArray[np.float64]
Block = NDArray[np.float64]


GRADIENT_PATHS = ("network", "full")
"""Paths of the slope gradients: the network output only (eq. 33-34), or it and the feed-forward."""
DEFAULT_GRADIENT_PATH = "network"
"""The default path; "Which gradient" (docs/paper/choices.md) gives the measurements behind it."""


class DeadZones(NamedTuple):
    """Where the weights adapt this step (:meth:`AdaptationLaw.dead_zones`).

    Attributes:
        slopes: Joints whose ``lambda1, lambda2`` adapt (outside epsilon_e), or None for every
            joint. Shape (nv,), boolean.
        gains: Joints whose ``k1, k2, k3`` adapt (outside epsilon_s), or None for every joint.
    """

    slopes: NDArray[np.bool_] | None
    gains: NDArray[np.bool_] | None

    def block(self, n: int) -> NDArray[np.bool_]:
        """The gate of every weight, rows as in :data:`WEIGHT_NAMES`. Shape (5, n), boolean."""
        gate = np.empty((5, n), dtype=bool)
        gate[0:2] = True if self.slopes is None else self.slopes
        gate[2:] = True if self.gains is None else self.gains
        return gate


def descent_step(
    values: NDArray[np.float64],
    e: NDArray[np.float64],
    edot: NDArray[np.float64],
    sensitivity: NDArray[np.float64],
    offset_input: float | NDArray[np.float64],
    learning_rates: NDArray[np.float64] | None = None,
    slope_active: NDArray[np.bool_] | None = None,
    gain_active: NDArray[np.bool_] | None = None,
    out: NDArray[np.float64] | None = None,
    slope_feedforward: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """The gradient step ``-eta dE/dw`` of the five weights, eq. (35)-(39): the one NNSMC gradient.

    Both adaptation laws step along it (:class:`GradientAdaptation` by ``eta``,
    :class:`~nnsmc_pin.controllers.learning_rate.NormalizedGradientAdaptation` normalized),
    :meth:`AdaptationLaw.gradient` is its negative without ``eta``, and the gradient study replays
    it (:mod:`nnsmc_pin.studies.gradient_study`); the kernel's twin is ``descent_direction`` of
    ``adaptation.hpp``, the same operations in the same order.

    With ``g = e S`` and ``c = -du/ds = k1 + k2 (1 - tanh^2 s) > 0``: ``-dE/dk = g (s, tanh s, K_o)``
    and ``-dE/dlambda = g c (e, e')``. With ``slope_feedforward`` ``f`` (the full gradient) the
    slopes add ``p = g f / lambda2``: ``-dE/dlambda1 = g c e - p``, ``-dE/dlambda2 = g c e' +
    p lambda1 / lambda2``. Shape-agnostic: ``values`` of shape (5, n) with ``e`` of
    shape (n,) for one run, or (5, n, m) with (n, m) for m runs in lockstep.

    Args:
        values: Weights ``(lambda1, lambda2, k1, k2, k3)``.
        e: Tracking error [rad].
        edot: Error rate [rad/s].
        sensitivity: ``dq_i/dtau_i`` [rad/(N m)].
        offset_input: The bias input K_o.
        learning_rates: eta, same shape as ``values``, or None for the descent direction
            ``-dE/dw`` itself.
        slope_active: Where the slopes adapt (outside epsilon_e), or None for everywhere.
        gain_active: Where the gains adapt (outside epsilon_s), or None for everywhere.
        out: Array to write the step into, same shape as ``values``.
        slope_feedforward: ``dtau_ff_i/dlambda_eqv_i`` [N m s] for the full gradient, or None for
            the network path only (eq. 38-39).
    """
    s = sliding_surface(values[0], values[1], e, edot)  # Eq. (19)
    ds_dlambda1, ds_dlambda2 = sliding_surface_gradient(e, edot)
    tanh_s = libm_tanh(s)
    g = e * sensitivity
    c = 1.0 - tanh_s * tanh_s
    c *= values[3]
    c += values[2]
    h = c * g
    path = None
    if slope_feedforward is not None:
        path = g * slope_feedforward
        path /= values[1]
    if slope_active is not None:
        h *= slope_active
        if path is not None:
            path *= slope_active
    if gain_active is not None:
        g *= gain_active
    step = np.empty_like(values) if out is None else out
    np.multiply(h, ds_dlambda1, out=step[0])  # Eq. (38)
    np.multiply(h, ds_dlambda2, out=step[1])  # Eq. (39)
    if path is not None:
        step[0] -= path  # Through the feed-forward's lambda_eqv, eq. (41)
        step[1] += path * (values[0] / values[1])
    np.multiply(g, s, out=step[2])  # Eq. (35)
    np.multiply(g, tanh_s, out=step[3])  # Eq. (36)
    np.multiply(g, offset_input, out=step[4])  # Eq. (37), with the K_o the paper drops
    if learning_rates is not None:
        step *= learning_rates
    return step


def require_feedforward(slope_feedforward: Vector | None) -> Vector:
    """``slope_feedforward`` itself; the full gradient cannot do without it.

    Raises:
        ConfigurationError: It is None.
    """
    if slope_feedforward is None:
        raise ConfigurationError(
            "The full gradient (gradient_path='full') needs slope_feedforward = "
            "dtau_ff/dlambda_eqv; the NNSMC controller computes it from its nominal model "
            "(ComputedTorque.slope_feedforward)."
        )
    return slope_feedforward
