"""The craft's physical subsystems, one module each, and their registry.

Every module declares a :class:`ses_sim.subsystem.Subsystem` (states, parameters,
stages, channels, contributions, wave terms, equilibrium part); :mod:`ses_sim.assembly`
builds the run from them. Registration order is the order in which contributions
are summed and channels are logged.

Adding a subsystem: write its module, add its config section to
:mod:`ses_sim.config`, and append its factory here (or call :func:`register` from
outside the package, as the tests do).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Callable

from . import (bag_plenum, bow_fingers, cushion, cushion_waves, excitation, fans, hydrostatics, radiation,
               rigid_body, stern_bag, vent_valves)

if TYPE_CHECKING:
    from ..config import Vessel
    from ..subsystem import Subsystem

#: A factory makes the subsystem instances a vessel has (none, one, or one per fan or valve).
Factory = Callable[["Vessel"], list["Subsystem"]]

REGISTRY: list[Factory] = [
    rigid_body.make,
    hydrostatics.make,
    fans.make,
    bow_fingers.make,
    cushion.make,
    stern_bag.make,
    cushion_waves.make,
    bag_plenum.make,
    radiation.make,
    excitation.make,
    vent_valves.make,
]


def register(factory: Factory) -> Factory:
    """Add a subsystem factory after the built-in ones; returns it (usable as a decorator)."""
    REGISTRY.append(factory)
    return factory


def unregister(factory: Factory) -> None:
    REGISTRY.remove(factory)


def subsystems_of(vessel: "Vessel") -> list["Subsystem"]:
    """The subsystem instances of a vessel, in registration order."""
    return [s for make in REGISTRY for s in make(vessel)]
