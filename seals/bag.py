"""Stern bag seal: the seal interface and its simple (foundation) model.

The interface (what every stern-seal model provides to the time loop)
-----------------------------------------------------------------------
Two kernels, so that the bag plenum can form the bag pressure between them:

* volumes: the bag plenum volume and the cushion volume the bag takes [m³];
* contact: from the craft's position, the water elevation at the seal and the bag
  pressure, the leakage gap, the contact length, and the force and moment on the hull.

A 2-D membrane bag (``docs/model.md``, "Stern bag") fills the same interface; its
volumes depend on the pressures, so it iterates between the two.

The simple model
----------------
A bag of fixed shape (stated volume, stated cushion volume taken) with a hull-fixed
lower edge.

* Water below the edge: a gap, and cushion air leaks under it (``c_d`` ≈ 1.0, a
  rounded orifice).
* Water above the edge: no gap; the bag sits on the water over a contact length
  ``immersion / tan(β)`` (a wedge-shaped bottom of slope β, capped at a stated
  maximum). Where the membrane lies flat on the water the water pressure equals the
  bag pressure, so the water pushes the craft up by ``p_s · width · contact length``,
  acting at the edge.

The cushion pressure on the bag's forward face is not a separate force here: its
horizontal projection lies inside the cushion footprint (which runs aft to the bag's
lower edge), so the cushion force ``p_c A_c`` already contains it.
"""

from __future__ import annotations

from numba import njit


# not cached on its own: compiled into ses_sim's generated right-hand side
@njit(error_model="numpy")
def simple_bag_volumes(bag_volume_m3: float, cushion_volume_taken_m3: float) -> tuple[float, float]:
    """(bag plenum volume, cushion volume taken by the bag) [m³]: both fixed in the simple bag."""
    return bag_volume_m3, cushion_volume_taken_m3


# not cached on its own: compiled into ses_sim's generated right-hand side
@njit(error_model="numpy")
def simple_bag_contact(x_edge_m: float, width_m: float, cot_slope: float, max_contact_m: float,
                       edge_height_m: float, z3_m: float, z5_rad: float, zeta_m: float,
                       p_bag_pa: float) -> tuple[float, float, float, float]:
    """Gap, contact length and the contact force of the simple bag (see the module docstring).

    Parameters
    ----------
    x_edge_m : x of the bag's lower edge [m]; width_m : its width [m].
    cot_slope : cotangent of the bottom slope β; max_contact_m : the longest contact [m].
    edge_height_m : height of the edge above the design waterline [m].
    z3_m, z5_rad : heave [m] and trim [rad, bow down +] from the design waterline.
    zeta_m : water elevation at the edge [m]; p_bag_pa : bag excess pressure [Pa].

    Returns
    -------
    (gap [m], contact length [m], vertical force on the hull [N, up +], its pitch
    moment [N m, bow down +] acting at the edge).
    """
    edge_above_water = edge_height_m + z3_m - x_edge_m * z5_rad - zeta_m
    immersion = max(-edge_above_water, 0.0)
    contact = min(immersion * cot_slope, max_contact_m)
    force = p_bag_pa * width_m * contact
    return max(edge_above_water, 0.0), contact, force, -force * x_edge_m
