"""Cushion-generated waves: the water the oscillating cushion pressure pushes away (Söding 1995).

With ``cushion.water_response = "strip2d"`` or ``"patch3d"`` the water under the cushion
also responds to the cushion pressure's oscillations: the 2-D pressure-strip response of
:mod:`ses_sim.hydro.cushion_waves` (the limit of deep side walls) or the 3-D free
rectangular patch's of :mod:`ses_sim.hydro.cushion_patch` (no walls) at the craft's speed
(docs/model.md, "Cushion-generated waves"), fitted per unit beam as
``ẋ = A x + B (p_c − p_c0)``, ``V_w = beam · C x`` (strictly proper: no algebraic loop
with the cushion's adiabatic law), is the volume V_w [m³] by which the water under the
cushion sits lower than the static depression p_c0/(ρg). The cushion's air volume grows
by V_w: this subsystem contributes ``−V_w`` to the cushion's summed signal
``cushion_volume_taken``.

With ``cushion.seal_water = "cushion_waves"`` (the 2-D strip only) the strip's surface
elevations at the cushion's two ends are fitted the same way, each with states of its
own, and added to the water the seal gaps and the wet deck see there (the cushion's
summed signals ``water_bow_seal`` and ``water_stern_seal``).

One state per fitted pole (conjugate pairs as 2×2 blocks), one stage per state, each
reading its block's states as a tuple (the contract's vector of signals), and one stage
for each output. At rest every state is zero, so the static equilibrium is unchanged.
"""

from __future__ import annotations

import numpy as np

import functools

from ..errors import ConfigError
from ..hydro.cushion_patch import patch_volume_transfer
from ..hydro.cushion_waves import (PatchStateSpace, end_elevation_transfer, fit_state_space, steady_volume,
                                   volume_transfer)
from ..subsystem import Channel, Contribution, Stage, State, Subsystem, kernel, row_dot

#: Default band of the fit [rad/s]: 1–20 rad/s about the ses35 cushion resonance (~11 rad/s).
DEFAULT_BAND = (1.0, 20.0)
#: largest accepted error of the fit, relative to the response's peak over the band
FIT_TOLERANCE = 0.01
#: the water models this subsystem takes (cushion.water_response), and what they are
MODELS = {"strip2d": "2-D strip", "patch3d": "3-D free patch"}
#: fit frequencies over the band: the strip's closed form costs microseconds a frequency, the
#: patch's θ quadrature ~0.1 s (its response at speed is smooth on this grid: tests)
N_OMEGA = {"strip2d": 300, "patch3d": 48}


@kernel
def state_rate(P, ab: int, row: float, x, p_cushion: float, p_ref: float) -> float:
    """Row ``row`` of ẋ = A x + B (p_c − p_ref); ``P[ab:]`` holds A row-major, then B."""
    i = int(row)
    n = len(x)
    return P[ab + n * n + i] * (p_cushion - p_ref) + row_dot(P, ab + i * n, x)


def fit_for_vessel(vessel, model: str = "strip2d", band: tuple[float, float] = DEFAULT_BAND,
                   n_omega: int | None = None, tolerance: float = FIT_TOLERANCE) -> PatchStateSpace:
    """The fitted response of the water under the vessel's cushion at its speed, per unit beam [m²/Pa].

    Parameters
    ----------
    vessel : Vessel
        Its cushion (ends, beam), environment and speed.
    model : {"strip2d", "patch3d"}
        The 2-D strip's V̂/p̂ per unit beam, or the 3-D patch's divided by the beam.
    band : (float, float)
        Fit band [rad/s].
    n_omega : int, optional
        Fit frequencies, evenly spaced over the band; by default ``N_OMEGA[model]``.
    tolerance : float
        Largest accepted max relative error of the fit.

    Raises :class:`ConfigError` when no fit reaches ``tolerance`` (at low speed the
    response oscillates quickly in frequency, the waves of the two cushion ends).
    """
    c, env = vessel.cushion, vessel.environment
    fit = _fit(model, c.x_aft_m, c.x_fwd_m, c.beam_m, vessel.speed_m_s, env.rho_water_kg_m3, env.g_m_s2, band,
               n_omega or N_OMEGA[model], tolerance)
    if fit.max_rel_error > tolerance:
        raise ConfigError(f"cushion.water_response: \"{model}\" at {vessel.operation.speed_kn:g} kn: the "
                          f"{MODELS[model]}'s response cannot be fitted within {100 * tolerance:g} % "
                          f"({100 * fit.max_rel_error:.1f} % at best; the waves of the two cushion ends make it "
                          "oscillate at low speed): use \"incident\", or a higher speed")
    return fit


@functools.lru_cache(maxsize=32)
def _fit(model: str, x_aft: float, x_fwd: float, beam: float, speed: float, rho: float, g: float,
         band: tuple[float, float], n_omega: int, tolerance: float) -> PatchStateSpace:
    # a study's cases repeat the fit with the same cushion: strip2d's costs a few tenths of a
    # second, patch3d's ~5 s (its transfer function)
    omega = np.linspace(band[0], band[1], n_omega)
    if model == "strip2d":
        v, _ = volume_transfer(omega, speed, x_aft, x_fwd, rho=rho, g=g)
        dc = float(steady_volume(speed, x_aft, x_fwd, rho=rho, g=g))
    else:
        per_beam = patch_volume_transfer(np.concatenate([[0.0], omega]), speed, x_aft, x_fwd, beam,
                                         rho=rho, g=g) / beam
        v, dc = per_beam[1:], float(per_beam[0].real)
    return fit_state_space(omega, v, dc, tolerance=tolerance)


def end_fits_for_vessel(vessel, band: tuple[float, float] = DEFAULT_BAND, n_omega: int = N_OMEGA["strip2d"],
                        tolerance: float = FIT_TOLERANCE) -> dict[str, PatchStateSpace]:
    """Fitted surface elevations of the 2-D strip at the cushion's ends, per unit pressure [m/Pa].

    Returns ``{"bow_seal": ζ̂(x_fwd)/p̂, "stern_seal": ζ̂(x_aft)/p̂}``, each imposing its
    ω = 0 value. Raises :class:`ConfigError` when either cannot be fitted within
    ``tolerance``.
    """
    c, env = vessel.cushion, vessel.environment
    fits = _end_fits(c.x_aft_m, c.x_fwd_m, vessel.speed_m_s, env.rho_water_kg_m3, env.g_m_s2, band, n_omega,
                     tolerance)
    for end, fit in fits.items():
        if fit.max_rel_error > tolerance:
            raise ConfigError(f"cushion.seal_water: the 2-D strip's elevation at the {end.replace('_', ' ')} "
                              f"cannot be fitted within {100 * tolerance:g} % at {vessel.operation.speed_kn:g} kn "
                              f"({100 * fit.max_rel_error:.1f} % at best): use \"incident\", or a higher speed")
    return fits


@functools.lru_cache(maxsize=32)
def _end_fits(x_aft: float, x_fwd: float, speed: float, rho: float, g: float, band: tuple[float, float],
              n_omega: int, tolerance: float) -> dict[str, PatchStateSpace]:
    omega = np.linspace(band[0], band[1], n_omega)
    ends = end_elevation_transfer(np.concatenate([[0.0], omega]), speed, x_aft, x_fwd, rho=rho, g=g)
    return {end: fit_state_space(omega, zeta[1:], float(zeta[0].real), tolerance=tolerance, max_order=30)
            for end, zeta in zip(("bow_seal", "stern_seal"), ends)}


class CushionWaves(Subsystem):
    """The water volume the cushion pressure oscillations displace.

    Parameters
    ----------
    vessel : Vessel
        Its cushion (ends, beam), environment and operation speed.
    fit : PatchStateSpace, optional
        A fit per unit beam [m²/Pa]; by default :func:`fit_for_vessel` of the vessel's
        ``cushion.water_response``.
    volume_sum : str
        The summed signal of volume taken from the cushion [m³] to which −V_w is added.
    end_fits : dict of str to PatchStateSpace, optional
        Fitted end elevations [m/Pa] by end (``"bow_seal"``, ``"stern_seal"``), added to
        the cushion's ``water_<end>``; by default :func:`end_fits_for_vessel` with
        ``cushion.seal_water = "cushion_waves"``, else none.
    """

    name = "cushion_waves"

    def __init__(self, vessel, fit: PatchStateSpace | None = None,
                 volume_sum: str = "cushion_volume_taken",
                 end_fits: dict[str, PatchStateSpace] | None = None) -> None:
        super().__init__(vessel)
        self.fit = fit if fit is not None else fit_for_vessel(vessel, vessel.cushion.water_response)
        self.volume_sum = volume_sum
        if end_fits is None:
            end_fits = end_fits_for_vessel(vessel) if vessel.cushion.seal_water == "cushion_waves" else {}
        # (parameter suffix, state prefix, fit, output scale, output signal) of each fitted response
        self._blocks = [("", "cushion_wave_x", self.fit, vessel.cushion.beam_m, "v_cushion_waves")] + [
            (f"_{end}", f"cushion_wave_{end.split('_')[0]}_x", f, 1.0, f"cushion_wave_{end}")
            for end, f in end_fits.items()]
        self.end_fits = dict(end_fits)

    def _names(self, prefix: str, fit: PatchStateSpace) -> tuple[str, ...]:
        return tuple(f"{prefix}{k}" for k in range(fit.order))

    def states(self):
        return tuple(State(n, "1", "state of a fitted cushion-wave response (internal scale)", f"d_{n}")
                     for _, prefix, fit, _, _ in self._blocks for n in self._names(prefix, fit))

    def parameters(self):
        out = {}
        for suffix, _, fit, scale, _ in self._blocks:
            out[f"ab{suffix}"] = np.concatenate([fit.a.ravel(), fit.b])
            out[f"c{suffix}"] = scale * fit.c
        out["rows"] = np.arange(max(fit.order for _, _, fit, _, _ in self._blocks), dtype=float)
        # the pressure about which the states oscillate: the equilibrium's
        out["p_ref"] = 0.0
        return out

    def stages(self):
        stages = []
        for suffix, prefix, fit, _, signal in self._blocks:
            names = self._names(prefix, fit)
            stages.append(Stage(row_dot, (f"P@c{suffix}", names), (signal,)))
            stages += [Stage(state_rate, (f"P@ab{suffix}", f"p.rows[{k}]", names, "p_cushion", "p.p_ref"),
                             (f"d_{n}",)) for k, n in enumerate(names)]
        return tuple(stages)

    def contributions(self):
        return (Contribution("v_cushion_waves", self.volume_sum, -1.0),) + tuple(
            Contribution(f"cushion_wave_{end}", f"water_{end}") for end in self.end_fits)

    def channels(self):
        return (Channel("v_cushion_waves", "m^3", "water pushed down under the cushion by its pressure "
                        "oscillations (fitted response, cushion.water_response)", "air"),) + tuple(
            Channel(f"cushion_wave_{end}", "m", f"cushion-generated wave elevation at the {end.replace('_', ' ')} "
                    "edge, added to the incident wave there (cushion.seal_water)", "waves")
            for end in self.end_fits)

    def equilibrium_parameters(self, trial):
        return {"p_ref": trial.unknowns["p_cushion_eq"]}


def make(vessel) -> list[Subsystem]:
    return [CushionWaves(vessel)] if vessel.cushion.water_response in MODELS else []
