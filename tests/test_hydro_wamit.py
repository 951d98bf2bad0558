"""WAMIT readers: hand-made files checked by hand, and a Capytaine export round trip."""

import numpy as np
import pytest
import xarray as xr
import capytaine as cpt
from capytaine.io.wamit import export_to_wamit, export_wamit_hst

from ses_sim.hydro.bem import solve_body
from ses_sim.hydro.dataset import from_capytaine
from ses_sim.hydro.mesh import box_demihull_mesh, demihull_lid
from ses_sim.hydro.wamit import read_wamit

RHO, G, L = 1025.0, 9.81, 2.5
TWO_PI = 2 * np.pi

# ---------------------------------------------------------------------------
# 1. Hand-written files. Two "hand" periods, PER = 2 pi (omega = 1) and
#    PER = pi (omega = 2), with the same nondimensional values so that only
#    the omega factor of the damping differs between them; eight filler periods
#    (diagonal entries only: missing off-diagonals must read as 0) to reach the
#    10 frequencies validate_hydro asks for; a PER = -1 (zero-frequency) block
#    that must be ignored and a PER = 0 (infinite-frequency) block for A_inf.
# ---------------------------------------------------------------------------
FILLER_PERIODS = (10.0, 9.0, 8.0, 7.0, 5.0, 4.0, 2.5, 2.0)
HAND_1 = """\
 -1.000000E+00   3   3   9.900000E+00
 -1.000000E+00   5   5   9.900000E+00
  0.000000E+00   3   3   4.000000E-01
  0.000000E+00   3   5  -2.000000E-01
  0.000000E+00   5   3  -3.000000E-01
  0.000000E+00   5   5   1.000000E-01
  6.283185307179586   3   3   5.000000E-01   2.000000E-01
  6.283185307179586   3   5   1.200000E-01   4.000000E-02
  6.283185307179586   5   3   8.000000E-02   2.000000E-02
  6.283185307179586   5   5   3.000000E-01   1.000000E-01
  6.283185307179586   1   1   7.000000E-01   7.000000E-01

  3.141592653589793   3   3   5.000000E-01   2.000000E-01
  3.141592653589793   3   5   1.200000E-01   4.000000E-02
  3.141592653589793   5   3   8.000000E-02   2.000000E-02
  3.141592653589793   5   5   3.000000E-01   1.000000E-01
"""
# Heave: Re 0.4, Im 0.3 (Mod 0.5, Pha +36.870 deg: leads the wave crest at x = 0).
# Pitch: -0.2 i (Pha -90 deg). A BETA = 0 heading with other values must be ignored.
HAND_3 = """\
  6.283185307179586   0.000000E+00   3   1.000000E+00   0.000000E+00   1.000000E+00   0.000000E+00
  6.283185307179586   0.000000E+00   5   1.000000E+00   0.000000E+00   1.000000E+00   0.000000E+00
  6.283185307179586   1.800000E+02   3   5.000000E-01   3.686990E+01   4.000000E-01   3.000000E-01
  6.283185307179586   1.800000E+02   5   2.000000E-01  -9.000000E+01   0.000000E+00  -2.000000E-01
  3.141592653589793   1.800000E+02   3   5.000000E-01   3.686990E+01   4.000000E-01   3.000000E-01
  3.141592653589793   1.800000E+02   5   2.000000E-01  -9.000000E+01   0.000000E+00  -2.000000E-01
"""
HAND_HST = """\
    3     3   1.200000E+00
    3     5  -4.000000E-01
    5     3  -4.000000E-01
    5     5   2.000000E+00
    1     1   0.000000E+00
"""


def _filler_1() -> str:
    return "".join(f"  {p:.6E}   {i}   {i}   1.000000E+00   1.000000E+00\n"
                   for p in FILLER_PERIODS for i in (3, 5))


def _filler_3() -> str:
    return "".join(f"  {p:.6E}   1.800000E+02   {i}   1.000000E+00   0.000000E+00"
                   "   1.000000E+00   0.000000E+00\n" for p in FILLER_PERIODS for i in (3, 5))


def _write(tmp_path, name="hand", one=None, three=None, hst=None):
    stem = tmp_path / name
    (tmp_path / f"{name}.1").write_text(HAND_1 + _filler_1() if one is None else one)
    (tmp_path / f"{name}.3").write_text(HAND_3 + _filler_3() if three is None else three)
    (tmp_path / f"{name}.hst").write_text(HAND_HST if hst is None else hst)
    return stem


def _read(stem, **kw):
    kw = {"length_scale_m": L, "rho": RHO, "g": G, "displaced_volume_m3": 0.75, **kw}
    return read_wamit(stem, **kw)


def test_hand_files_read_back_by_hand(tmp_path):
    ds = _read(_write(tmp_path), draft_m=0.4)
    hp = dict(influenced_dof="Heave", radiating_dof="Pitch")
    ph = dict(influenced_dof="Pitch", radiating_dof="Heave")
    hh = dict(influenced_dof="Heave", radiating_dof="Heave")
    pp = dict(influenced_dof="Pitch", radiating_dof="Pitch")

    # Ascending finite omega = 2 pi / PER; PER = 0 and PER = -1 are not frequencies.
    periods = np.array(FILLER_PERIODS + (TWO_PI, np.pi))
    np.testing.assert_allclose(ds.omega.values, np.sort(TWO_PI / periods))
    w1, w2 = 1.0, 2.0

    # A_inf from PER = 0:  rho L^3 = 1025 * 2.5^3 = 16015.625;  rho L^4 = 40039.0625;
    # rho L^5 = 100097.65625.  Row I = influenced (force) DOF, J = radiating.
    a_inf = ds.added_mass_inf
    assert float(a_inf.sel(hh)) == pytest.approx(0.40 * 16015.625)         # 6406.25
    assert float(a_inf.sel(hp)) == pytest.approx(-0.20 * 40039.0625)       # -8007.8125 (I=3,J=5)
    assert float(a_inf.sel(ph)) == pytest.approx(-0.30 * 40039.0625)       # -12011.71875 (I=5,J=3)
    assert float(a_inf.sel(pp)) == pytest.approx(0.10 * 100097.65625)      # 10009.765625

    for w in (w1, w2):
        am = ds.added_mass.sel(omega=w)
        b = ds.radiation_damping.sel(omega=w)
        assert float(am.sel(hh)) == pytest.approx(0.50 * 16015.625)        # 8007.8125
        assert float(am.sel(hp)) == pytest.approx(0.12 * 40039.0625)       # 4804.6875
        assert float(am.sel(ph)) == pytest.approx(0.08 * 40039.0625)       # 3203.125
        assert float(am.sel(pp)) == pytest.approx(0.30 * 100097.65625)     # 30029.296875
        # Damping carries an extra omega: B = Bbar rho L^k omega.
        assert float(b.sel(hh)) == pytest.approx(0.20 * 16015.625 * w)     # 3203.125 * w
        assert float(b.sel(hp)) == pytest.approx(0.04 * 40039.0625 * w)    # 1601.5625 * w
        assert float(b.sel(ph)) == pytest.approx(0.02 * 40039.0625 * w)    # 800.78125 * w
        assert float(b.sel(pp)) == pytest.approx(0.10 * 100097.65625 * w)  # 10009.765625 * w
        # Excitation: rho g L^2 = 10055.25 * 6.25 = 62845.3125; rho g L^3 = 157113.28125.
        x3 = complex(ds.excitation.sel(omega=w, influenced_dof="Heave"))
        x5 = complex(ds.excitation.sel(omega=w, influenced_dof="Pitch"))
        assert x3 == pytest.approx(25138.125 + 18853.59375j)               # (0.4 + 0.3i) 62845.3125
        assert x5 == pytest.approx(-31422.65625j)                          # -0.2i * 157113.28125
        # e^{+i omega t}, no conjugation: heave leads the crest at x = 0 by 36.87 deg.
        assert np.degrees(np.angle(x3)) == pytest.approx(36.8699, abs=1e-3)
        assert np.degrees(np.angle(x5)) == pytest.approx(-90.0)

    # Filler period (no off-diagonal lines) -> coupling 0.
    assert float(ds.added_mass.sel(omega=TWO_PI / 10.0).sel(hp)) == 0.0

    # Hydrostatics: rho g L^2 = 62845.3125, rho g L^3 = 157113.28125, rho g L^4 = 392783.203125.
    c = ds.hydrostatic_stiffness
    assert float(c.sel(hh)) == pytest.approx(1.2 * 62845.3125)             # 75414.375
    assert float(c.sel(hp)) == pytest.approx(-0.4 * 157113.28125)          # -62845.3125
    assert float(c.sel(pp)) == pytest.approx(2.0 * 392783.203125)          # 785566.40625
    assert ds.displaced_volume.item() == 0.75
    assert ds.attrs["draft_m"] == 0.4 and ds.attrs["rho"] == RHO and ds.attrs["n_hulls"] == 1


def test_hand_files_n_hulls_mgzg_and_path_forms(tmp_path):
    stem = _write(tmp_path)
    one = _read(stem)
    two = _read([f"{stem}.hst", f"{stem}.3", f"{stem}.1"], n_hulls=2, mgzg_Nm=1000.0)
    for name in ("added_mass", "radiation_damping", "added_mass_inf", "excitation"):
        np.testing.assert_allclose(two[name].values, 2 * one[name].values)
    c1, c2 = one.hydrostatic_stiffness.values, two.hydrostatic_stiffness.values
    assert c2[1, 1] == pytest.approx(2 * (c1[1, 1] + 1000.0))   # -m g z_G of WAMIT's C55 removed
    assert c2[0, 0] == pytest.approx(2 * c1[0, 0])
    same = _read({"1": f"{stem}.1", "3": f"{stem}.3", "hst": f"{stem}.hst"})
    xr.testing.assert_identical(same.drop_attrs(), _read(f"{stem}.1").drop_attrs())


@pytest.mark.parametrize("case, kwargs, exc, match", [
    ("missing_file", {}, FileNotFoundError, r"\.hst file not found"),
    ("malformed", {}, ValueError, r"hand\.1 line 8: malformed"),
    ("short_line", {}, ValueError, r"hand\.1 line 7: .*needs 5 columns"),
    ("no_inf", {}, ValueError, r"no PER=0 \(infinite-frequency\)"),
    ("ok", {"dofs": ("Heave", "Roll")}, ValueError,
     r"no added-mass at PER=0 s.*entry for DOF Roll"),
    ("ok", {"heading_deg": 90.0}, ValueError,
     r"no heading BETA=90 deg .*headings in file: \[0\.0, 180\.0\]"),
    ("bad_phase", {}, ValueError, r"hand\.3 line 3: Mod/Pha"),
    ("ok", {"displaced_volume_m3": None}, ValueError, r"pass displaced_volume_m3"),
])
def test_error_messages(tmp_path, case, kwargs, exc, match):
    one, three = HAND_1 + _filler_1(), HAND_3 + _filler_3()
    lines = one.splitlines(keepends=True)
    if case == "malformed":
        one = "".join(lines[:7] + ["  6.28  3  5  0.12  abc\n"] + lines[8:])
    elif case == "short_line":
        one = "".join(lines[:6] + ["  6.283185307179586   3   3   5.0E-01\n"] + lines[7:])
    elif case == "no_inf":
        one = "".join(l for l in lines if not l.split() or float(l.split()[0]) != 0.0)
    elif case == "bad_phase":   # phase lag written instead of lead
        three = three.replace("3.686990E+01", "-3.686990E+01", 1)
    stem = _write(tmp_path, one=one, three=three)
    if case == "missing_file":
        (tmp_path / "hand.hst").unlink()
    with pytest.raises(exc, match=match) as info:
        _read(stem, **kwargs)
    assert "\n" not in str(info.value)


# ---------------------------------------------------------------------------
# 2. Round trip through Capytaine's own WAMIT exporter.
# ---------------------------------------------------------------------------
BOX_L, BOX_B, BOX_T, PANEL, X0 = 3.0, 0.5, 0.3, 0.25, 0.6   # 80 hull + 24 lid panels
# The exporter writes "%12.6e": 7 significant digits, so each number is off by
# at most 5e-7 relative. B = Bbar rho L^k omega combines two rounded numbers
# (Bbar and PER), hence up to 1e-6; 2e-6 leaves a margin. The excitation's
# real and imaginary parts are rounded separately (|error| <= 7.1e-7 |X|).
RTOL = 2e-6


@pytest.fixture(scope="module")
def round_trip(tmp_path_factory):
    # Box moved forward by X0 so that heave-pitch coupling and the excitation
    # phases are far from trivial.
    mesh = box_demihull_mesh(BOX_L, BOX_B, BOX_T, PANEL).translated_x(X0)
    lid = demihull_lid(BOX_L, BOX_B, BOX_T, PANEL).translated_x(X0)
    raw = solve_body(mesh, lid, np.linspace(0.5, 4.0, 10), rho=RHO, g=G, progress=False)
    # export_wamit_hst needs a 6x6 matrix: use a 6-DOF body on the same mesh, its
    # centre of mass on the waterline at x = 0 so that no -m g z_G term enters.
    volume = BOX_L * BOX_B * BOX_T
    body6 = cpt.FloatingBody(mesh=mesh, dofs=cpt.rigid_body_dofs(rotation_center=(0, 0, 0)),
                             center_of_mass=(0, 0, 0), mass=RHO * volume)
    c6 = body6.compute_hydrostatic_stiffness(rho=RHO, g=G)
    stem = str(tmp_path_factory.mktemp("wamit") / "box")
    export_to_wamit(raw, stem, exports=("1", "3"))
    export_wamit_hst(xr.Dataset({"hydrostatic_stiffness": c6}).assign_coords(rho=RHO, g=G),
                     stem + ".hst")
    c2 = c6.sel(influenced_dof=["Heave", "Pitch"], radiating_dof=["Heave", "Pitch"]).values
    ref = from_capytaine(raw, hydrostatic_stiffness=c2, displaced_volume=volume, draft_m=BOX_T)
    back = read_wamit(stem, rho=RHO, g=G, displaced_volume_m3=volume, draft_m=BOX_T)
    return raw, stem, ref, back


def test_round_trip_matches_from_capytaine(round_trip):
    _, _, ref, back = round_trip
    np.testing.assert_allclose(back.omega.values, ref.omega.values, rtol=1e-6)
    for name in ("added_mass", "radiation_damping", "added_mass_inf", "excitation",
                 "hydrostatic_stiffness", "displaced_volume"):
        assert back[name].dims == ref[name].dims
        np.testing.assert_allclose(back[name].values, ref[name].values, rtol=RTOL, atol=0,
                                   err_msg=name)
    # The excitation phase is a real test here: the box is off-centre.
    phase = np.angle(back.excitation.values / ref.excitation.values)
    assert np.max(np.abs(phase)) < 2e-6
    assert np.ptp(np.angle(ref.excitation.sel(influenced_dof="Heave").values)) > 1.0
    assert abs(float(ref.added_mass_inf.sel(influenced_dof="Heave", radiating_dof="Pitch"))) > 100
    for key in ("rho", "g", "draft_m", "n_hulls", "forward_speed", "water_depth"):
        assert back.attrs[key] == ref.attrs[key]
    assert back.added_mass.attrs["units"] == ref.added_mass.attrs["units"]


def test_capytaine_exporter_writes_i_j_transposed(round_trip, tmp_path):
    """Capytaine 3.0.0's export_wamit_1 writes I = radiating, J = influenced DOF.

    WAMIT's I is the force (influenced) mode. Zero-speed Capytaine matrices are
    symmetric to ~1e-16, so the round trip above cannot see it; an artificially
    asymmetric matrix does. If this test fails, Capytaine fixed its exporter:
    delete this test (read_wamit follows WAMIT and needs no change).
    """
    raw, stem, ref, _ = round_trip
    skewed = raw.copy(deep=True)
    skewed["added_mass"].loc[dict(influenced_dof="Heave", radiating_dof="Pitch")] *= 1.5
    new = str(tmp_path / "skewed")
    export_to_wamit(skewed, new, exports=("1",))
    back = read_wamit({"1": new + ".1", "3": stem + ".3", "hst": stem + ".hst"},
                      rho=RHO, g=G, displaced_volume_m3=1.0)
    a_hp = ref.added_mass_inf.sel(influenced_dof="Heave", radiating_dof="Pitch").item()
    got = back.added_mass_inf
    a_ph_read = got.sel(influenced_dof="Pitch", radiating_dof="Heave").item()
    a_hp_read = got.sel(influenced_dof="Heave", radiating_dof="Pitch").item()
    assert a_ph_read == pytest.approx(1.5 * a_hp, rel=RTOL)   # the skewed entry landed in I=5, J=3
    assert a_hp_read == pytest.approx(a_hp, rel=RTOL)
