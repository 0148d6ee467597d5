"""A parametric airwake behind a ship's hangar: a model with a few documented parameters, not CFD
data.

Over a frigate's flight deck the wind over the deck separates at the hangar's roof and side
edges: behind the hangar face it leaves a recirculation region of slow air, a downdraft where
the separated flow curls down towards the deck, and a turbulent shear layer at the height of the
roof. This module gives those three effects closed forms that scale with the wind over the deck
``U`` (velocities proportional to ``U``: the flow pattern of a bluff body does not change with
the Reynolds number once it is large), in coordinates aligned with the relative wind:

* ``xi``: distance downstream of the hangar face (m), along the direction the air moves;
* ``zeta``: lateral distance from the wake's centreline through the hangar's centre (m);
* ``eta``: height above the deck (m).

With ``s = max(0, cos beta)`` for a wind from ``beta`` off the bow (the hangar shelters the deck
only from winds from ahead; a wind from astern meets the deck first), ``H`` the roof's height,
``b`` the hangar's half-width, ``L_r`` the recirculation length, ``l_0`` a 0.5 m ramp behind the
face and ``delta = delta_0 + growth xi`` the shear layer's thickness::

    g_x(xi)    = (1 - exp(-xi / l_0)) exp(-xi / L_r)             (0 upstream of the face)
    g_z(eta)   = 1 below the roof, exp(-((eta - H) / delta)^2) above it
    g_y(zeta)  = exp(-(zeta / b)^4)
    deficit    = k_def s g_x g_z g_y                 (fraction of U lost, along the wind)
    downdraft  = k_dd s (xi / L_r) exp(1 - xi / L_r) g_z g_y        (fraction of U, downwards)
    turbulence = 1 + k_sh s exp(-((eta - H) / delta)^2) exp(-xi / L_t) g_y (factor on ambient)

Far from the ship (``xi``, ``|zeta|`` or ``eta`` large) the deficit and the downdraft vanish and
the turbulence factor tends to 1: the free stream. The shapes are symmetric about the wake's
centreline. The defaults (a 5 m roof 10 m ahead of the landing point, a 40 % deficit, a downdraft
of 15 % of ``U`` peaking one recirculation length behind the face, the turbulence doubled in the
shear layer) are of the order reported for the simple frigate shape (SFS) in wind tunnels and
CFD; they are a model to vary, not a ship's data, and the model knows nothing of vortices shed
from the hangar's side edges or of winds from abeam, where the deck's own wake dominates.
"""

from __future__ import annotations

import math

from shipland.jit import kernel

#: Length (m) over which the wake builds up behind the hangar face (keeps it continuous there).
RAMP_LENGTH_M = 0.5


@kernel
def airwake_factors(xi_m: float, zeta_m: float, eta_m: float, strength: float,
                    hangar_height_m: float, half_width_m: float, deficit: float,
                    downdraft: float, recirculation_length_m: float, shear_thickness_m: float,
                    shear_growth: float, shear_turbulence: float,
                    turbulence_decay_m: float) -> tuple[float, float, float]:
    """``(deficit, downdraft, turbulence factor)`` of the airwake at wake coordinates ``xi``,
    ``zeta``, ``eta`` (m, module docstring): the first two as fractions of the wind over the
    deck, the last a factor on the ambient turbulence. ``strength`` is ``max(0, cos beta)``."""
    if strength <= 0.0 or xi_m <= 0.0:
        return 0.0, 0.0, 1.0
    lateral = math.exp(-((zeta_m / half_width_m) ** 4))
    thickness = shear_thickness_m + shear_growth * xi_m
    shear = math.exp(-(((eta_m - hangar_height_m) / thickness) ** 2))
    vertical = 1.0 if eta_m <= hangar_height_m else shear
    streamwise = xi_m / recirculation_length_m
    along = (1.0 - math.exp(-xi_m / RAMP_LENGTH_M)) * math.exp(-streamwise)
    wake = strength * vertical * lateral
    return (deficit * wake * along,
            downdraft * wake * streamwise * math.exp(1.0 - streamwise),
            1.0 + shear_turbulence * strength * shear * lateral
            * math.exp(-xi_m / turbulence_decay_m))
