"""The linear frequency-domain model against the time-domain runs, and the harmonic fit.

The linear model linearises the time loop's own right-hand side and takes the hull's
radiation from the BEM data at each encounter frequency; the time loop takes it from
the state-space fit. At small amplitude the two must agree (issue 10's criterion:
0.5 % of each channel's peak in magnitude, 1° in phase).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ses_sim.hydro.complex_values import merge_complex, split_complex
from ses_sim.analysis.harmonics import harmonic_fit
from ses_sim.analysis.linear import linear_rao
from ses_sim.analysis.rao import RaoOptions, rao_set, wave_frequency_of
from ses_sim.config import load_vessel, with_value
from ses_sim.hull import read_hull_data

CHANNELS = ("heave", "pitch", "p_cushion")
#: wave steepness of the small-amplitude runs: the cushion pressure moves by well under 5 % of its mean
SMALL_KA = 0.0005


def test_harmonic_fit_recovers_harmonics_and_drift_exactly():
    omega = 1.7
    t = np.arange(0.0, 10 * 2 * math.pi / omega, 0.01)
    c1, c2, c3 = 0.8 * np.exp(0.4j), 0.15 * np.exp(-2.0j), 0.05 * np.exp(1.1j)
    x = (3.0 + 0.02 * (t - 0.5 * (t[0] + t[-1])) + np.real(c1 * np.exp(1j * omega * t))
         + np.real(c2 * np.exp(2j * omega * t)) + np.real(c3 * np.exp(3j * omega * t)))
    fit = harmonic_fit(t, x, omega, n_harmonics=3)
    assert abs(fit.first - c1) < 1e-10
    assert np.max(np.abs(fit.harmonics - [c1, c2, c3])) < 1e-10
    assert abs(fit.mean - 3.0) < 1e-10 and abs(fit.drift - 0.02) < 1e-10
    assert fit.higher_share == pytest.approx(math.hypot(abs(c2), abs(c3)) / abs(c1), rel=1e-9)
    # without the drift term the trend leaks into the first harmonic
    assert abs(harmonic_fit(t, x, omega, n_harmonics=3, drift=False).first - c1) > 1e-3


def test_complex_values_round_trip_as_capytaine_stores_them():
    import xarray as xr

    ds = xr.Dataset({"x": ("omega", np.array([1 + 2j, -3j]), {"units": "m/m"})}, coords={"omega": [1.0, 2.0]})
    split = split_complex(ds)
    assert split.x.dims == ("complex", "omega") and list(split.complex.values) == ["re", "im"]
    assert not np.iscomplexobj(split.x.values)
    back = merge_complex(split)
    assert np.array_equal(back.x.values, ds.x.values) and back.x.attrs == {"units": "m/m"}


def _pitch_resonance(vessel) -> float:
    """Encounter frequency [rad/s] of the linear model's largest pitch response."""
    top = float(read_hull_data(vessel)[0].omega.max())
    we = np.linspace(0.2, top, 200)
    lin = merge_complex(linear_rao(vessel, wave_frequency_of(we, vessel.speed_m_s, vessel.environment.g_m_s2)))
    return float(we[np.argmax(np.abs(lin.pitch.values))])


@pytest.mark.parametrize("speed_kn", [0.0, 50.0])
def test_time_domain_raos_agree_with_the_linear_model(speed_kn):
    vessel = with_value(load_vessel("ses35"), "operation.speed_kn", speed_kn, "test")
    g = vessel.environment.g_m_s2
    top = float(read_hull_data(vessel)[0].omega.max())
    # 0.3 x the pitch resonance up to the BEM data's top (below 1.5 x the cushion resonance)
    we = np.linspace(0.3 * _pitch_resonance(vessel), top, 14)
    omega = wave_frequency_of(we, vessel.speed_m_s, g)
    lin = merge_complex(linear_rao(vessel, omega))
    td = merge_complex(rao_set(vessel, omega, [SMALL_KA], RaoOptions(), workers=2, progress=False)).isel(steepness=0)
    assert (td.status == "completed").all() and td.settled.all()
    # small amplitude as the criterion means it: gaps open, cushion pressure within 5 % of its mean
    assert float(td.closed_share_bow.max()) == 0.0 and float(td.closed_share_stern.max()) == 0.0
    excursion = np.abs(td.p_cushion.values) * td.amplitude.values / td.p_cushion_mean.values
    assert excursion.max() <= 0.05
    for name in CHANNELS:
        a, b = lin[name].values, td[name].values
        peak = np.abs(a).max()
        magnitude_error = np.abs(np.abs(b) - np.abs(a)) / peak
        assert magnitude_error.max() <= 0.005, (name, we[magnitude_error.argmax()], magnitude_error.max())
        significant = np.abs(a) > 0.05 * peak  # a phase is defined where there is a response
        phase_error = np.abs(np.degrees(np.angle(b[significant] / a[significant])))
        assert phase_error.max() <= 1.0, (name, phase_error.max())
    # the means of the linear model are the equilibrium's, which the runs keep at this amplitude
    assert td.p_cushion_mean.values == pytest.approx(lin.p_cushion.attrs["mean"], rel=1e-3)


def test_above_the_bem_data_the_linear_model_continues_with_the_kernels_tails():
    """At 50 kn the cushion resonance (8.9 rad/s) is met above the BEM data (4.7 rad/s).

    The linear model continues A and B with the tails the kernels and the fit assume
    (B ∝ ω⁻³, A − A∞ ∝ ω⁻²); the time loop's fit carries the same tail, so the two still
    agree, if less closely than on the data (here within 1 % of each peak and 1°).
    """
    vessel = load_vessel("ses35")
    g = vessel.environment.g_m_s2
    top = float(read_hull_data(vessel)[0].omega.max())
    we = np.linspace(top, 14.0, 9)
    omega = wave_frequency_of(we, vessel.speed_m_s, g)
    with pytest.raises(Exception, match="hydro data"):
        linear_rao(vessel, omega)  # refused unless the tails are asked for
    lin = merge_complex(linear_rao(vessel, omega, above_data="tail"))
    assert not lin.hull_from_bem.values[1:].any()
    td = merge_complex(rao_set(vessel, omega, [SMALL_KA], RaoOptions(), workers=2, progress=False)).isel(steepness=0)
    for name in CHANNELS:
        a, b = lin[name].values, td[name].values
        peak = np.abs(a).max()
        assert np.max(np.abs(np.abs(b) - np.abs(a))) / peak <= 0.01, name
        significant = np.abs(a) > 0.05 * peak
        assert np.abs(np.degrees(np.angle(b[significant] / a[significant]))).max() <= 1.0, name
    # the cushion resonance is inside: the pressure RAO peaks within the range
    assert 0 < int(np.argmax(np.abs(lin.p_cushion.values))) < we.size - 1


def test_long_waves_lift_the_craft_with_the_water_and_tilt_it_with_the_static_stiffness():
    """The quasi-static limit, at the lowest BEM frequency (0.1 rad/s, a 6 km wave, at 0 kn).

    The craft rises with the wave (heave RAO 1). In pitch the wave slope −ik ζ brings
    every water-referenced stiffness (waterplane, cushion) with it, but not gravity's
    −m g z_G: the pitch RAO is the slope times (K55 + m g z_G) / K55, with K55 the static
    pitch stiffness of the time loop (:func:`ses_sim.equilibrium.static_stiffness`).
    """
    from ses_sim import waves
    from ses_sim.equilibrium import equilibrium_of, static_stiffness
    from ses_sim.hull import attach_hydrodynamics, load_hull_hydrodynamics

    vessel = with_value(load_vessel("ses35"), "operation.speed_kn", 0.0, "test")
    lin = merge_complex(linear_rao(vessel, np.array([0.1])))
    assert abs(complex(lin.heave.values[0]) - 1.0) < 1e-3
    eq = equilibrium_of(vessel)
    model = attach_hydrodynamics(eq.model, load_hull_hydrodynamics(vessel, eq), waves.calm(), 0.005,
                                 memory=False)[0]
    k55 = static_stiffness(model, eq.state())[1, 1]
    gravity = vessel.mass.mass_kg * vessel.environment.g_m_s2 * vessel.mass.zg_m
    slope = -1j * float(lin.wavenumber.values[0])  # η5 = −∂ζ/∂x = −ik ζ: bow down where the surface falls forward
    ratio = complex(lin.pitch.values[0]) / slope
    assert abs(ratio.imag) < 1e-3
    assert ratio.real == pytest.approx((k55 + gravity) / k55, rel=0.01)
