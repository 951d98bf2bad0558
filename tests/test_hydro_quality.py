"""Kernel-quality report on ses35: spikes found and removed, clean data unflagged,
non-decaying kernels, bad input."""

from importlib import resources

import numpy as np
import pytest

from ses_sim.hydro.dataset import load_hydro
from ses_sim.hydro.quality import (box_irregular_frequency, clean_irregular, detect_irregular,
                           format_report, kernel_quality_report)

HH = dict(influenced_dof="Heave", radiating_dof="Heave")


@pytest.fixture(scope="module")
def ds0():
    return load_hydro(resources.files("ses_sim.vessels") / "ses35.hydro.nc")


def with_spike(ds, omega=2.0, fraction_of_peak=0.2):
    out = ds.copy(deep=True)
    peak = float(np.abs(ds.radiation_damping.sel(HH)).max())
    nearest = float(ds.omega.sel(omega=omega, method="nearest"))
    out.radiation_damping.loc[dict(omega=nearest, **HH)] += fraction_of_peak * peak
    return out


def test_clean_data_gives_no_flags(ds0):
    report = kernel_quality_report(ds0, 40.0, speed_m_s=25.72)
    assert not report.flagged.any()
    assert int(report.n_spikes.sum()) == 0
    assert bool(report.decay_ok.all())
    assert report.attrs["lid_used"] == "yes"
    text = format_report(report)
    assert "Flagged frequencies: none" in text and "Pitch-Pitch" in text and "4.7 rad/s" in text


def test_spike_in_b33_is_detected_and_removed(ds0):
    spiked = with_spike(ds0)
    found = detect_irregular(spiked)
    assert list(found.omega.values[found.flagged.values]) == [2.0]
    assert bool(found.damping_spike.sel(omega=2.0, **HH))
    assert int(found.damping_spike.sum()) == 1
    cleaned = clean_irregular(spiked)
    assert cleaned.omega.size == ds0.omega.size - 1 and 2.0 not in cleaned.omega.values
    assert cleaned.attrs["removed_omega"] == [2.0]
    assert not detect_irregular(cleaned).flagged.any()
    assert "2 rad/s" in format_report(kernel_quality_report(spiked, 40.0))


def test_no_lid_flags_the_irregular_band(ds0):
    assert box_irregular_frequency(35.0, 1.0, 1.4) == pytest.approx(5.5, abs=0.1)  # docs/model.md, BEM data
    # ses35's own (7.4 rad/s) is above its BEM range: a wider box puts it inside.
    w_irr = box_irregular_frequency(35.0, 1.6, 1.4)
    fake = ds0.assign_attrs(beam_m=1.6, draft_m=1.4, source="lid=False")
    found = detect_irregular(fake)
    assert found.attrs["omega_irregular"] == pytest.approx(w_irr)
    band = found.irregular_band.values
    assert band.any() and np.all(np.abs(ds0.omega.values[band] - w_irr) <= 0.1 * w_irr + 1e-12)
    assert np.array_equal(found.flagged.values, band)
    with_lid = detect_irregular(ds0.assign_attrs(beam_m=1.6, draft_m=1.4))
    assert with_lid.attrs["lid_used"] == "yes" and not with_lid.irregular_band.any()


def test_non_decaying_kernel_is_flagged(ds0):
    # A gap-type resonance 0.01 rad/s wide rings for ~100 s, far past a 30 s window.
    w = np.unique(np.round(np.concatenate([ds0.omega.values, np.arange(1.9, 2.1, 0.005)]), 6))
    ringing = ds0.interp(omega=w)
    peak = float(ds0.radiation_damping.sel(HH).max())
    ringing.radiation_damping.loc[HH] = (ringing.radiation_damping.sel(HH).values
                                         + 10 * peak / (1 + ((w - 2.0) / 0.01) ** 2))
    with pytest.raises(ValueError, match="not decayed.*Heave-Heave"):
        kernel_quality_report(ringing, 30.0)
    with pytest.warns(RuntimeWarning, match="Heave-Heave: [0-9.]+"):
        report = kernel_quality_report(ringing, 30.0, on_not_decayed="warn")
    assert not bool(report.decay_ok.sel(HH))
    assert "BAD" in format_report(report)


def test_too_few_frequencies(ds0):
    with pytest.raises(ValueError, match="only 5 frequencies"):
        kernel_quality_report(ds0.isel(omega=slice(0, 5)), 20.0)


def test_nan_is_rejected(ds0):
    bad = ds0.copy(deep=True)
    bad.added_mass.loc[dict(omega=1.0, **HH)] = np.nan
    with pytest.raises(ValueError, match="'added_mass' has 1 NaN"):
        kernel_quality_report(bad, 20.0)


def test_plot_hydro_writes_png(ds0, tmp_path):
    from ses_sim.hydro.forward_speed import apply_forward_speed, forward_speed_kernels
    from ses_sim.hydro.plots import plot_hydro

    u = 25.72
    k = forward_speed_kernels(ds0, u, np.arange(0, 30.0, 0.01))
    fit = {("Heave", "Heave"): (ds0.omega.values, ds0.added_mass.sel(HH).values,
                                ds0.radiation_damping.sel(HH).values)}
    path = tmp_path / "hydro.png"
    fig = plot_hydro(apply_forward_speed(ds0, u), path, kernel_ds=k, state_space=fit)
    assert path.stat().st_size > 50_000
    # 4 pairs x (A, B, K) + 2 diagonal rows x (|X|, phase)
    assert len(fig.axes) == 4 * 3 + 2 * 2
    path2 = tmp_path / "bare.png"
    assert len(plot_hydro(ds0, path2).axes) == 4 * 2 + 2 * 2 and path2.stat().st_size > 20_000
