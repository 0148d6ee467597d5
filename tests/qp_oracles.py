"""The closed-form solution of the visibility QP (66) with two rows, kept as an oracle: the loop
solves two or more rows with the dense QP solver (``shipland.numerics.slack_qp``), and the
tests check it against this exact active-set solution. One row the loop projects in closed form
itself (``shipland.numerics.slack_qp.project_halfspace_into``); its references are
quadprog, daqp and the dense solver."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def project_two_halfspaces_into(u_nominal: np.ndarray, f_rows: np.ndarray, bounds: np.ndarray,
                                out: np.ndarray) -> int:
    """The QP (66) with two rows: ``argmin ||U_con - U||^2`` s.t. ``F_i U_con <= E_i``, i = 0, 1.

    Exact active-set enumeration (the KKT point of a strictly convex QP is unique): none, row 0,
    row 1, both (2x2 Gram system with non-negative multipliers). ``out`` (3,) gets ``U_con``
    (m/s^2). Returns the active set as a bit mask (0, 1, 2 or 3), or -1 if the two half-spaces
    do not intersect (antiparallel rows); ``out`` is then the projection onto the more violated
    row.
    """
    r0 = 0.0
    r1 = 0.0
    g00 = 0.0
    g11 = 0.0
    g01 = 0.0
    for i in range(3):
        r0 += f_rows[0, i] * u_nominal[i]
        r1 += f_rows[1, i] * u_nominal[i]
        g00 += f_rows[0, i] * f_rows[0, i]
        g11 += f_rows[1, i] * f_rows[1, i]
        g01 += f_rows[0, i] * f_rows[1, i]
    r0 -= bounds[0]
    r1 -= bounds[1]
    if r0 <= 0.0 and r1 <= 0.0:
        for i in range(3):
            out[i] = u_nominal[i]
        return 0
    tol0 = 1e-12 * (abs(bounds[0]) + np.sqrt(g00) * (abs(u_nominal[0]) + abs(u_nominal[1])
                                                   + abs(u_nominal[2])))
    tol1 = 1e-12 * (abs(bounds[1]) + np.sqrt(g11) * (abs(u_nominal[0]) + abs(u_nominal[1])
                                                   + abs(u_nominal[2])))
    if r0 > 0.0 and r1 - r0 / g00 * g01 <= tol1:  # row 0 alone
        mu = r0 / g00
        for i in range(3):
            out[i] = u_nominal[i] - mu * f_rows[0, i]
        return 1
    if r1 > 0.0 and r0 - r1 / g11 * g01 <= tol0:  # row 1 alone
        mu = r1 / g11
        for i in range(3):
            out[i] = u_nominal[i] - mu * f_rows[1, i]
        return 2
    det = g00 * g11 - g01 * g01
    if det > 1e-12 * g00 * g11:
        mu0 = (g11 * r0 - g01 * r1) / det
        mu1 = (g00 * r1 - g01 * r0) / det
        if mu0 >= 0.0 and mu1 >= 0.0:
            for i in range(3):
                out[i] = u_nominal[i] - mu0 * f_rows[0, i] - mu1 * f_rows[1, i]
            return 3
    k = 0 if r0 / np.sqrt(g00) >= r1 / np.sqrt(g11) else 1
    mu = (r0 if k == 0 else r1) / (g00 if k == 0 else g11)
    for i in range(3):
        out[i] = u_nominal[i] - mu * f_rows[k, i]
    return -1


def loop_filter_qp(u_nominal, rows, bounds):
    """The loop's solution of the same QP
    (:func:`shipland.numerics.slack_qp.project_onto_rows_into`) for ``rows`` of shape (3,) or
    (k, 3): ``(U_con, active, solved)``."""
    from shipland.numerics.qp import make_qp_work
    from shipland.numerics.slack_qp import project_onto_rows_into

    rows = np.atleast_2d(np.asarray(rows, dtype=np.float64))
    bounds = np.atleast_1d(np.asarray(bounds, dtype=np.float64))
    out = np.empty(3)
    active, solved = project_onto_rows_into(np.asarray(u_nominal, dtype=np.float64), rows,
                                            bounds, rows.shape[0], make_qp_work(4, 8), out)
    return out, bool(active), bool(solved)
