"""The translational controller block (22)-(28) with the Chebyshev estimator (29)-(33): the
error ``delta1``, ``zeta2_dot`` (24), the basis ``Phi`` and its rate, ``W_hat`` (30), ``D_hat``
(29) and the nominal input ``U`` (28); the rates of the auxiliary systems (23)-(24) and of the
weight-law integrals (30).

With the literal freeze rule of (30) (``controller.estimator.freeze_rule``), a row of ``W_hat``
is held while ``|(W_hat Phi)_i| >= Theta_i``: a discrete update after each step's evaluation
(:func:`freeze_update`) freezes and releases rows, with offsets that keep ``W_hat`` continuous,
and the step is evaluated again when a row changed. With ``controller.estimator.full_rate_height_m``
the rate of (30) is ``chi`` up to that feature height and ``chi (full_rate_height_m / h)^2``
above it, ``h`` the feature height low-passed over ``height_time_constant_s``: ``W_hat = chi A -
P`` (:mod:`shipland.control.chebyshev`).

=================  ==========================================================================
reads              output: ``q_ctrl``, ``q_d``, ``set_point_accel``; rates: ``u_applied``
                   (``command_compensation``)
writes             ``delta1``, ``zeta2_dot``, ``d_hat``, ``d_hat_raw``, ``u_nominal`` (3 each;
                   logged), ``frozen_rows`` (1; logged)
keeps              ``zeta1``, ``zeta1_dot``, ``zeta2``, ``rho`` (3 each), ``w_m``, ``w_n``
                   (57 each, 3 x 19 row-major; continuous); freeze rule: the frozen rows, their
                   held values and the release offsets (discrete); with the rate set by the
                   height, ``w_p`` (57) in place of ``w_n`` and ``rate_height`` (1, m)
=================  ==========================================================================
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from shipland.control.chebyshev import (
    ESTIMATOR_STATE,
    ESTIMATOR_STATE_HEIGHT_RATE,
    N_BASIS,
    chebyshev_basis_into,
    chebyshev_basis_rate_into,
    disturbance_estimate_into,
    height_scaled_rate,
    release_offsets,
    update_freeze,
    varying_rate_weight_estimate_into,
    weight_estimate_into,
    weight_integral_rate_into,
)
from shipland.control.translational import (
    TRANSLATIONAL_STATE,
    control_input_into,
    error_variable_into,
    rho_rate_into,
    saturating_terms_into,
    zeta1_acceleration_into,
    zeta2_rate_into,
)
from shipland.framework.block import Block, Output, RunContext, Update
from shipland.jit import inline_kernel
from shipland.numerics.arrays import put


class TranslationalGains(NamedTuple):
    """``controller.translational``: auxiliary systems (23)-(24) and control (28)."""

    alpha: float
    k_alpha: float
    k_beta: float
    k_m: float
    k_n: float
    k_gamma: float
    command_compensation: bool
    l1: float
    l2: float


class EstimatorParams(NamedTuple):
    """``controller.estimator``: the Chebyshev network (29)-(33)."""

    chi: float
    sigma: float
    theta_d: np.ndarray  # (3,) m/s^2
    freeze_rule: bool
    zeta1_scale_m: float
    zeta2_scale_m: float
    bounded_inputs: bool
    full_rate_height_m: float  # the rate of (30) scaled above this feature height (inf: chi)
    height_time_constant_s: float  # of the height's low-pass that sets that rate


class TranslationalParams(NamedTuple):
    translational: TranslationalGains
    estimator: EstimatorParams
    gravity_mps2: float


class TranslationalWork(NamedTuple):
    delta1: np.ndarray  # (3,) m
    zeta2_dot: np.ndarray  # (3,) m/s
    d_hat: np.ndarray  # (3,) m/s^2
    d_hat_raw: np.ndarray  # (3,) m/s^2
    u_nominal: np.ndarray  # (3,) m/s^2
    frozen_rows: np.ndarray  # (1,)
    phi: np.ndarray  # (19,)
    dphi: np.ndarray  # (19,)
    w_hat: np.ndarray  # (3, 19)
    w_unfrozen: np.ndarray  # (3, 19) W_hat of every row without the freeze (freeze rule)
    saturating: np.ndarray  # (3,) the saturating terms of (23), (28)
    zeta1_n: np.ndarray  # (3,) Chebyshev inputs, scaled
    zeta1_dot_n: np.ndarray
    zeta2_n: np.ndarray
    zeta2_dot_n: np.ndarray
    frozen: np.ndarray  # (3,) 1.0 for rows of W_hat frozen by the literal rule of (30)
    frozen_before: np.ndarray  # (3,)
    w_hold: np.ndarray  # (3, 19) frozen rows' values
    w_offset: np.ndarray  # (3, 19) offsets that keep W_hat continuous on release


def translational_params(cfg, context: RunContext) -> TranslationalParams:
    t, e = cfg.controller.translational, cfg.controller.estimator
    return TranslationalParams(
        translational=TranslationalGains(**{f: getattr(t, f)
                                            for f in TranslationalGains._fields}),
        estimator=EstimatorParams(
            chi=e.chi, sigma=e.sigma, theta_d=np.asarray(e.theta_d, dtype=np.float64).copy(),
            freeze_rule=e.freeze_rule, zeta1_scale_m=e.zeta1_scale_m,
            zeta2_scale_m=e.zeta2_scale_m, bounded_inputs=e.bounded_inputs,
            full_rate_height_m=(np.inf if e.full_rate_height_m is None
                                else e.full_rate_height_m),
            height_time_constant_s=e.height_time_constant_s),
        gravity_mps2=cfg.helicopter.gravity_mps2,
    )


#: The work of the estimator whose rate the feature height sets: the fields of
#: :class:`TranslationalWork`, then ``a_int`` (3, 19: ``A = (M + zeta2_dot Phi^T) / k_gamma``)
#: and ``rate`` (3: ``chi(t)`` (1/s), its rate (1/s^2), the height's rate (m/s)).
HeightRateWork = NamedTuple("HeightRateWork", [
    *((name, np.ndarray) for name in TranslationalWork._fields),
    ("a_int", np.ndarray), ("rate", np.ndarray)])


def translational_work(params: TranslationalParams, out) -> TranslationalWork:
    return TranslationalWork(
        out("delta1", 3), out("zeta2_dot", 3), out("d_hat", 3), out("d_hat_raw", 3),
        out("u_nominal", 3), out("frozen_rows", 1), np.zeros(N_BASIS), np.zeros(N_BASIS),
        np.zeros((3, N_BASIS)), np.zeros((3, N_BASIS)), np.zeros(3), np.zeros(3), np.zeros(3),
        np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros((3, N_BASIS)),
        np.zeros((3, N_BASIS)))


def height_rate_work(params: TranslationalParams, out) -> HeightRateWork:
    return HeightRateWork(*translational_work(params, out), np.zeros((3, N_BASIS)), np.zeros(3))


# the block's state: zeta1, zeta1_dot, zeta2, rho (3 each), then w_m, w_n (57 each); with the
# rate set by the height, w_m, w_p (57 each) and the low-passed height (1)
_M0 = 12
_N0 = _M0 + 3 * N_BASIS
_H0 = _N0 + 3 * N_BASIS


@inline_kernel
def _basis_into(x, q_ctrl, q_d, params, work) -> None:
    """(22), (24) and (32)-(33): ``delta1``, ``zeta2_dot``, the basis ``Phi`` and its rate."""
    t, e = params.translational, params.estimator
    zeta1 = x[0:3]
    zeta1_dot = x[3:6]
    zeta2 = x[6:9]
    rho = x[9:12]
    error_variable_into(q_ctrl, q_d, zeta1, zeta2, work.delta1)
    zeta2_rate_into(rho, work.delta1, t.k_gamma, work.zeta2_dot)
    for i in range(3):  # Chebyshev inputs, scaled to order one (1 m: unscaled, as the paper)
        work.zeta1_n[i] = zeta1[i] / e.zeta1_scale_m
        work.zeta1_dot_n[i] = zeta1_dot[i] / e.zeta1_scale_m
        work.zeta2_n[i] = zeta2[i] / e.zeta2_scale_m
        work.zeta2_dot_n[i] = work.zeta2_dot[i] / e.zeta2_scale_m
        if e.bounded_inputs:  # x = tanh(zeta / scale), x_dot = (1 - x^2) zeta_dot / scale
            work.zeta1_n[i] = np.tanh(work.zeta1_n[i])
            work.zeta1_dot_n[i] *= 1.0 - work.zeta1_n[i] ** 2
            work.zeta2_n[i] = np.tanh(work.zeta2_n[i])
            work.zeta2_dot_n[i] *= 1.0 - work.zeta2_n[i] ** 2
    chebyshev_basis_into(work.zeta1_n, work.zeta2_n, work.phi)
    chebyshev_basis_rate_into(work.zeta1_n, work.zeta1_dot_n, work.zeta2_n, work.zeta2_dot_n,
                              work.dphi)


@inline_kernel
def _command_into(x, set_point_accel, params, work) -> None:
    """From ``W_hat`` (the freeze rule's rows held): ``D_hat`` (29) and ``U`` of (28)."""
    t, e = params.translational, params.estimator
    zeta1 = x[0:3]
    zeta1_dot = x[3:6]
    frozen = work.frozen
    if e.freeze_rule:
        for r in range(3):
            for j in range(N_BASIS):
                work.w_unfrozen[r, j] = work.w_hat[r, j] + work.w_offset[r, j]
                work.w_hat[r, j] = (work.w_hold[r, j] if frozen[r] > 0.0
                                    else work.w_unfrozen[r, j])
    disturbance_estimate_into(work.w_hat, work.phi, e.theta_d, work.d_hat, work.d_hat_raw)
    saturating_terms_into(zeta1, zeta1_dot, t.k_alpha, t.k_beta, t.k_m, t.k_n, work.saturating)
    control_input_into(work.saturating, work.d_hat, params.gravity_mps2, work.u_nominal)
    work.u_nominal[2] += set_point_accel[0]  # q_ddot = U - g e3 + D must also follow q_d_ddot
    work.frozen_rows[0] = frozen[0] + frozen[1] + frozen[2]


@inline_kernel
def translational_output(x, q_ctrl, q_d, set_point_accel, params, work) -> None:
    """(22)-(33): ``U`` of (28) into ``work.u_nominal`` (m/s^2), with ``D_hat`` (29) and the
    freeze rule's rows held."""
    _basis_into(x, q_ctrl, q_d, params, work)
    w_m = x[_M0:_N0]  # (3, 19) row-major, flat: a reshape costs a call
    w_n = x[_N0:_N0 + 3 * N_BASIS]
    weight_estimate_into(w_m, w_n, work.zeta2_dot, work.phi, params.estimator.chi,
                         params.translational.k_gamma, params.estimator.sigma, work.w_hat)
    _command_into(x, set_point_accel, params, work)


@inline_kernel
def height_rate_output(x, q_ctrl, q_d, set_point_accel, params, work) -> None:
    """(22)-(33) with the rate of (30) set by the low-passed feature height
    (:func:`~shipland.control.chebyshev.height_scaled_rate`): ``W_hat = chi A - P``."""
    _basis_into(x, q_ctrl, q_d, params, work)
    e = params.estimator
    height = x[_H0]
    chi, dchi_dheight = height_scaled_rate(e.chi, height, e.full_rate_height_m)
    height_rate = (q_ctrl[2] - height) / e.height_time_constant_s
    work.rate[0] = chi
    work.rate[1] = dchi_dheight * height_rate
    work.rate[2] = height_rate
    varying_rate_weight_estimate_into(x[_M0:_N0], x[_N0:_N0 + 3 * N_BASIS], work.zeta2_dot,
                                      work.phi, chi, params.translational.k_gamma,
                                      work.a_int, work.w_hat)
    _command_into(x, set_point_accel, params, work)


@inline_kernel
def _auxiliary_rates_into(x, xdot, u_applied, params, work) -> None:
    """Rates of the auxiliary systems (23)-(24) and of ``M`` of (30)."""
    t = params.translational
    zeta1_dot = x[3:6]
    zeta2 = x[6:9]
    put(xdot, 0, zeta1_dot)
    zeta1_acceleration_into(work.saturating, zeta2, work.zeta2_dot, t.l1, t.l2,
                            xdot[3:6])  # (23), its terms of (28)
    if t.command_compensation:  # (23) driven by the passed-on U_con: no wind-up of D_hat
        for i in range(3):
            xdot[3 + i] += u_applied[i] - work.u_nominal[i]
    put(xdot, 6, work.zeta2_dot)
    rho_rate_into(work.delta1, zeta2, work.zeta2_dot, t.alpha, t.k_gamma, t.l1, t.l2,
                  xdot[9:12])
    weight_integral_rate_into(zeta2, work.zeta2_dot, work.delta1, work.phi, work.dphi, t.alpha,
                              t.l1, t.l2, xdot[_M0:_N0])


@inline_kernel
def translational_rates(x, xdot, u_applied, params, work) -> None:
    """Derivatives of the auxiliary systems (23)-(24) and of the weight-law integrals (30)."""
    _auxiliary_rates_into(x, xdot, u_applied, params, work)
    m_dot = xdot[_M0:_N0]  # (3, 19) row-major, flat
    n_dot = xdot[_N0:_N0 + 3 * N_BASIS]
    frozen = work.frozen
    for r in range(3):
        for j in range(N_BASIS):
            if frozen[r] > 0.0:
                m_dot[r * N_BASIS + j] = 0.0
                n_dot[r * N_BASIS + j] = 0.0
            else:
                n_dot[r * N_BASIS + j] = work.w_hat[r, j]


@inline_kernel
def height_rate_rates(x, xdot, u_applied, params, work) -> None:
    """Derivatives of (23)-(24), of ``M`` and ``P`` of (30) at its varying rate
    (``P_dot = chi_dot A + sigma chi W_hat``) and of the low-passed height."""
    _auxiliary_rates_into(x, xdot, u_applied, params, work)
    p_dot = xdot[_N0:_N0 + 3 * N_BASIS]
    chi, chi_dot = work.rate[0], work.rate[1]
    sigma = params.estimator.sigma
    for r in range(3):
        for j in range(N_BASIS):
            p_dot[r * N_BASIS + j] = chi_dot * work.a_int[r, j] + sigma * chi * work.w_hat[r, j]
    xdot[_H0] = work.rate[2]


@inline_kernel
def freeze_update(params, work) -> bool:
    """The literal freeze rule of (30) after a step's evaluation: rows freeze while
    ``|(W_hat Phi)_i| >= Theta_i`` and are released below it, with the offsets that keep
    ``W_hat`` continuous (from every row's ``W_hat`` without the freeze, ``w_unfrozen``).
    Returns True when a row froze or was released (the step is evaluated again)."""
    for i in range(3):
        work.frozen_before[i] = work.frozen[i]
    changed = update_freeze(work.frozen, work.w_hold, work.w_hat, work.d_hat_raw,
                            params.estimator.theta_d)
    if changed:
        release_offsets(work.frozen_before, work.frozen, work.w_hold, work.w_offset,
                        work.w_unfrozen)
    return changed


_STATE = TRANSLATIONAL_STATE + ESTIMATOR_STATE
_OUTPUTS = (Output("delta1", 3, log="delta1"), Output("zeta2_dot", 3, log="zeta2_dot"),
            Output("d_hat", 3, log="d_hat"), Output("d_hat_raw", 3, log="d_hat_raw"),
            Output("u_nominal", 3, log="u_nominal"), Output("frozen_rows", 1, log="frozen_rows"))

TRANSLATIONAL = Block(
    name="translational", variant="output saturation",
    summary="velocity-free sliding-mode control (22)-(28), Chebyshev estimator (29)-(33)",
    make_params=translational_params, make_work=translational_work, state=_STATE,
    state_outputs={}, outputs=_OUTPUTS, output=translational_output,
    rates=translational_rates)

TRANSLATIONAL_FREEZE = Block(
    name="translational", variant="literal freeze rule of (30)",
    summary="(22)-(33) with the rows of W_hat frozen by the literal rule of (30)",
    make_params=translational_params, make_work=translational_work, state=_STATE,
    outputs=_OUTPUTS, output=translational_output, rates=translational_rates,
    updates=(Update(freeze_update, when="step_outputs", reevaluate=True),),
    discrete=("frozen", "w_hold", "w_offset"))


TRANSLATIONAL_HEIGHT_RATE = Block(
    name="translational", variant="output saturation, the rate of (30) set by the height",
    summary="(22)-(33) with the estimator's rate chi scaled down above "
            "controller.estimator.full_rate_height_m",
    make_params=translational_params, make_work=height_rate_work,
    state=TRANSLATIONAL_STATE + ESTIMATOR_STATE_HEIGHT_RATE, state_outputs={},
    outputs=_OUTPUTS, output=height_rate_output, rates=height_rate_rates)


def translational_block(cfg) -> Block:
    """The translational block of a validated scenario: with the literal freeze rule, or the
    rate of (30) set by the feature height (``controller.estimator.full_rate_height_m``)."""
    e = cfg.controller.estimator
    if e.freeze_rule:
        return TRANSLATIONAL_FREEZE
    return TRANSLATIONAL if e.full_rate_height_m is None else TRANSLATIONAL_HEIGHT_RATE
