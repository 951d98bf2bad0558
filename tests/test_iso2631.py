"""ISO 2631-1:1997 weightings (ses_sim.analysis.iso2631): the standard's tables, the digital filter, dose values."""

from __future__ import annotations

import dataclasses
from decimal import Decimal

import numpy as np
import pytest
import scipy.signal as sig

from ses_sim.analysis import iso2631

# ISO 2631-1:1997 Table 3 (principal weightings, W_k and W_d) and the W_f column of the same
# table: weighting factors x 1000 at the nominal one-third-octave mid-band frequencies, as printed.
# The standard computes them at the nominal (not the exact 10^(n/10)) frequencies.
_BANDS_K_D = "0.1 0.125 0.16 0.2 0.25 0.315 0.4 0.5 0.63 0.8 1 1.25 1.6 2 2.5 3.15 4 5 6.3 8 " \
             "10 12.5 16 20 25 31.5 40 50 63 80"
_TABLE_WK = "31.2 48.6 79.0 121 182 263 352 418 459 477 482 484 494 531 631 804 967 1039 1054 1036 " \
            "988 902 768 636 513 405 314 246 186 132"
_TABLE_WD = "62.4 97.3 158 243 365 530 713 853 944 992 1011 1008 968 890 776 642 512 409 323 253 " \
            "212 161 125 100 80.0 63.2 49.4 38.8 29.5 21.1"
_BANDS_F = "0.02 0.025 0.0315 0.04 0.05 0.063 0.08 0.1 0.125 0.16 0.2 0.25 0.315 0.4 0.5 0.63 0.8 " \
           "1 1.25 1.6 2 2.5 3.15 4"
_TABLE_WF = "24.2 37.7 59.7 97.1 157 267 461 695 895 1006 992 854 619 384 224 116 53.0 23.5 9.98 3.77 " \
            "1.55 0.64 0.25 0.097"


def _table(name: str) -> list[tuple[float, str]]:
    bands, values = {"k": (_BANDS_K_D, _TABLE_WK), "d": (_BANDS_K_D, _TABLE_WD),
                     "f": (_BANDS_F, _TABLE_WF)}[name]
    rows = list(zip(map(float, bands.split()), values.split(), strict=True))
    if name == "d":
        # The printed W_d factor at 10 Hz, 212, is off its own Annex A formula (201.7) by 5 % and off
        # the geometric mean of its neighbours (sqrt(253 x 161) = 201.8): a misprint, left out.
        rows = [(f, v) for f, v in rows if f != 10.0]
    return rows


def _table_misfits(response, name: str) -> list[tuple[float, str, float]]:
    """Table entries the response ``response(f) -> complex`` misses by more than 1 in the last digit."""
    misfits = []
    for f_hz, printed in _table(name):
        unit = float(Decimal(1).scaleb(Decimal(printed).as_tuple().exponent))
        value = 1000.0 * abs(complex(response(f_hz)))
        if abs(value - float(printed)) > unit:
            misfits.append((f_hz, printed, value))
    return misfits


@pytest.mark.parametrize("name", ["k", "d", "f"])
def test_analog_weighting_reproduces_the_standards_table(name):
    """|W| at the one-third-octave frequencies is the ISO 2631-1:1997 Table 3 factor to ±1 in its last digit.

    Table 3 of ISO 2631-1:1997 gives W_k, W_d and W_f (x 1000) rounded to 3 or 4 significant
    digits; a computed value within one unit of the last printed digit is what rounding allows.
    """
    assert _table_misfits(lambda f: iso2631.weighting_response(name, f), name) == []


@pytest.mark.parametrize("name", ["k", "f"])
def test_every_stage_is_needed_to_meet_the_table(name):
    """Leaving out any one stage (high-pass, low-pass, a-v transition, upward step) breaks the table match."""
    stages = iso2631.weighting_stages(name)
    assert {label for label, _, _ in stages} >= {"high-pass", "low-pass", "a-v transition", "upward step"}
    for left_out in range(len(stages)):
        kept = [st for i, st in enumerate(stages) if i != left_out]

        def response(f_hz, kept=kept):
            s = 2j * np.pi * f_hz
            return np.prod([np.polyval(num, s) / np.polyval(den, s) for _, num, den in kept])

        assert _table_misfits(response, name), f"W_{name} without its {stages[left_out][0]} still fits"


_FIELDS = ["f1", "f2", "f3", "f4", "q4", "f5", "q5", "f6", "q6", "gain"]


@pytest.mark.parametrize(("name", "field"), [(n, f) for n in ("k", "f") for f in _FIELDS
                                             if np.isfinite(getattr(iso2631.WEIGHTINGS[n], f))])
def test_a_three_percent_change_of_any_parameter_breaks_the_table(monkeypatch, name, field):
    """The table comparison is sharp enough to pin every finite parameter of Annex A to within 3 %."""
    w = iso2631.WEIGHTINGS[name]
    monkeypatch.setitem(iso2631.WEIGHTINGS, name, dataclasses.replace(w, **{field: 1.03 * getattr(w, field)}))
    assert _table_misfits(lambda f: iso2631.weighting_response(name, f), name)


@pytest.mark.parametrize("name", ["k", "d", "f"])
@pytest.mark.parametrize("fs_hz", [20.0, 50.0, 100.0, 200.0, 400.0])
def test_digital_filter_matches_the_analog_weighting_well_below_nyquist(name, fs_hz):
    """The bilinear-transform filter against the analog stages it realises at ``fs``.

    Within 1 % in magnitude and 1° in phase up to fs/20; up to fs/10, where the bilinear
    transform's frequency warping alone is 3.4 %, within 3.5 % (W_k, W_d); W_f's steep skirt
    above 1 Hz is held to 1 % where W_f is at least 1/10 of its peak and to 0.1 % of the peak.
    """
    f = np.geomspace(0.01 if name == "f" else 0.1, fs_hz / 10.0, 400)
    _, h = sig.sosfreqz(iso2631.weighting_sos(name, fs_hz), worN=f, fs=fs_hz)
    ha = iso2631.weighting_response(name, f, fs_hz)
    rel = np.abs(h) / np.abs(ha) - 1.0
    low = f <= fs_hz / 20.0
    assert np.max(np.abs(np.angle(h[low] / ha[low], deg=True))) < 1.0
    if name == "f":
        peak = np.max(np.abs(ha))
        main = np.abs(ha) >= 0.1 * peak
        assert np.max(np.abs(rel[main])) < 0.01
        assert np.max(np.abs(np.abs(h) - np.abs(ha))) < 1e-3 * peak
    else:
        assert np.max(np.abs(rel[low])) < 0.01
        assert np.max(np.abs(rel)) < 0.035


def test_the_100_hz_band_limit_is_dropped_only_near_nyquist():
    """W_k's f2 = 100 Hz low-pass is kept at 400 Hz, dropped at 200 Hz (f2 >= 0.45 fs); W_f's 0.63 Hz always kept."""
    assert iso2631.keeps_low_pass("k", 400.0)
    assert not iso2631.keeps_low_pass("k", 200.0)
    assert "low-pass" not in [label for label, _, _ in iso2631.weighting_stages("k", 200.0)]
    assert iso2631.keeps_low_pass("f", 20.0)
    for fs_hz in (200.0, 400.0):
        _, h = sig.sosfreqz(iso2631.weighting_sos("k", fs_hz), worN=[1.0, 5.0], fs=fs_hz)
        np.testing.assert_allclose(np.abs(h), np.abs(iso2631.weighting_response("k", [1.0, 5.0])), rtol=5e-3)


def _sine(amplitude, f_hz, fs_hz, duration_s):
    t = np.arange(round(duration_s * fs_hz)) / fs_hz
    return amplitude * np.sin(2.0 * np.pi * f_hz * t), t.size / fs_hz


@pytest.mark.parametrize(("f_hz", "fs_hz"), [(0.1, 20.0), (0.2, 20.0), (0.5, 50.0), (0.16, 100.0)])
def test_msdv_of_a_sinusoid_is_the_closed_form(f_hz, fs_hz):
    """MSDV of A sin(2π f t) over T is |W_f(f)| A/√2 √T: one hour, so W_f's start-up (τ ≈ 3 s) is negligible."""
    acc, duration = _sine(1.3, f_hz, fs_hz, 3600.0)
    expected = abs(iso2631.weighting_response("f", f_hz)) * 1.3 / np.sqrt(2.0) * np.sqrt(duration)
    assert iso2631.msdv(acc, fs_hz) == pytest.approx(expected, rel=5e-3)


@pytest.mark.parametrize(("f_hz", "fs_hz"), [(1.0, 50.0), (5.0, 200.0), (8.0, 400.0), (0.5, 20.0)])
def test_vdv_of_a_sinusoid_is_the_closed_form(f_hz, fs_hz):
    """VDV of A sin(2π f t) over T: (∫ (|W_k| A sin)⁴ dt)^(1/4) = |W_k(f)| A (3T/8)^(1/4)."""
    acc, duration = _sine(0.8, f_hz, fs_hz, 300.0)
    expected = abs(iso2631.weighting_response("k", f_hz)) * 0.8 * (3.0 * duration / 8.0) ** 0.25
    assert iso2631.vdv(acc, fs_hz) == pytest.approx(expected, rel=5e-3)


def test_weighted_rms_carries_the_upward_step():
    """a_w of a 1 Hz and a 5 Hz sinusoid: the table's 0.482 and 1.039 times A/√2 (without H_s 1 Hz gives 0.96)."""
    for f_hz, factor in ((1.0, 0.482), (5.0, 1.039)):
        acc, _ = _sine(2.0, f_hz, 200.0, 200.0)
        assert iso2631.weighted_rms(acc, 200.0) == pytest.approx(factor * 2.0 / np.sqrt(2.0), rel=5e-3)


def test_weighted_filters_along_the_time_axis():
    """A 2-D record is weighted row by row, as each row alone."""
    acc = np.vstack([_sine(1.0, 0.2, 20.0, 60.0)[0], _sine(0.5, 2.0, 20.0, 60.0)[0]])
    out = iso2631.weighted(acc, 20.0, "Wk")
    np.testing.assert_allclose(out[1], iso2631.weighted(acc[1], 20.0, "k"))
    np.testing.assert_allclose(iso2631.weighted(acc.T, 20.0, "W_k", axis=0), out.T)


def test_bad_input():
    with pytest.raises(ValueError, match="unknown ISO 2631-1 weighting"):
        iso2631.weighting_sos("x", 100.0)
    with pytest.raises(ValueError, match="sample rate"):
        iso2631.weighting_sos("k", 0.0)
