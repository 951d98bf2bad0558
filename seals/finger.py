"""Bow finger seal (Moulijn §5, Söding).

The fingers hang along a line that rises forward at the finger angle τ from a
hull-fixed lower edge. Where the water stands below the edge there is a gap and air
leaks under it. Where the water stands above the edge the fingers bend back at the
water surface: no leakage, and the cushion's forward end moves forward along the
finger line to where that line meets the water, by ``immersion / tan τ``. The
longer cushion moves the pressure centre forward, which gives a pitch moment.

The fingers are open to the cushion and carry no load of their own in this model
(water friction neglected, as in Moulijn): their effect on the craft is entirely
through the cushion footprint and the leakage gap.
"""

from __future__ import annotations

from numba import njit


# not cached on its own: compiled into ses_sim's generated right-hand side
@njit(error_model="numpy")
def finger_seal(x_edge_m: float, cot_angle: float, edge_height_m: float, z3_m: float, z5_rad: float,
                zeta_m: float) -> tuple[float, float, float]:
    """Gap, immersion and effective forward end of the cushion at the bow finger seal.

    Parameters
    ----------
    x_edge_m : x of the finger tips (the cushion's forward end at rest) [m].
    cot_angle : cotangent of the finger angle τ.
    edge_height_m : height of the tips above the design waterline [m].
    z3_m, z5_rad : heave [m] and trim [rad, bow down +] of the craft from the design waterline.
    zeta_m : water elevation at the tips [m].

    Returns
    -------
    (gap [m] >= 0, immersion of the tips [m] >= 0, forward end of the cushion footprint [m]).
    """
    edge_above_water = edge_height_m + z3_m - x_edge_m * z5_rad - zeta_m
    gap = max(edge_above_water, 0.0)
    immersion = max(-edge_above_water, 0.0)
    return gap, immersion, x_edge_m + immersion * cot_angle
