"""Cushion modes of the air-cushion supported barge of Pinkster et al. (1998), frequency domain.

The barge's walls and a lid at the inner water level carrying a piston and cosine modes,
solved with Capytaine and coupled with heave, roll and pitch
(:mod:`ses_sim.hydro.cushion_modes`). Checked here:

- the particulars the model reproduces from the geometry (Table I's displacement, air
  share, GM_T and GM_L), the mesh, and the volume bookkeeping of the modes;
- the natural frequencies against Table I within 5 % on a CI-coarse mesh, one and two
  cushions, with their convergence in the lid panels and the number of modes printed;
- the reduction: the modes switched off (a rigid inner surface) put the heave frequency
  far too high;
- the long-wave limits (the barge and its inner water follow the wave) and the
  cushion-pressure RAO's zeros where the wavelength is the cushion length and half of it
  (their §5.4.2);
- the complete cosine basis against one DOF per lid panel, and the BEM cache.

The CI mesh has 0.125 m lid panels (460 panels, 120 on the lid). On the finest meshes of
``benchmarks/bench_cushion_modes.py`` (0.04 m lid, 3 584 panels, one cushion; 0.05 m,
2 460 panels, two cushions) the frequencies are those in ``CONVERGED``; the CI mesh is
within 2 % of them (heave 1.7 % high, roll and pitch within 0.3 %, two-cushion pitch
1.5 % high), and the tests below print by how much (``pytest -s``). With an empty BEM
cache the module solves eight small cases (about 19 s on a busy shared 2-core machine);
with the cache (``$SES_SIM_CACHE`` or ``~/.cache/ses-sim/bem``), about 7 s.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
import xarray as xr

from ses_sim.hydro import cushion_modes as cm

DOFS = ("Heave", "Roll", "Pitch")
#: Pinkster et al. (1998), Table I [rad/s].
TABLE_I = {1: {"Heave": 5.00, "Roll": 2.96, "Pitch": 4.33},
           2: {"Heave": 5.00, "Roll": 2.97, "Pitch": 4.97}}
#: The finest meshes of benchmarks/bench_cushion_modes.py (results/bench_cushion_modes.md) [rad/s].
CONVERGED = {1: {"Heave": 5.061, "Roll": 3.025, "Pitch": 4.338},
             2: {"Heave": 5.091, "Roll": 3.043, "Pitch": 5.023}}
CI_PANEL = 0.125                                            # resolves 7.85 rad/s
OMEGA = np.concatenate([[1.0, 1.5], np.arange(2.0, 7.501, 0.25)])
OMEGA_NF = np.arange(2.0, 6.001, 0.25)                      # the 0.19 m lid resolves 6.36 rad/s
G = 9.81


def _solve(n_cushions, panel, omega, **kw):
    barge = cm.AcssBarge.pinkster_1998(n_cushions)
    t0 = time.perf_counter()
    ds = cm.solve_cushion_modes(barge, omega, panel, cache=True, **kw)
    return ds, time.perf_counter() - t0


def _freqs(ds) -> dict[str, float]:
    nf = cm.natural_frequencies(ds, DOFS)
    return {d: float(nf.omega_n.sel(rigid_dof=d)) for d in DOFS}


def _row(label: str, f: dict, ref: dict) -> str:
    return (f"  {label:<34} " + "  ".join(f"{d} {f[d]:.3f} ({100 * (f[d] / ref[d] - 1):+.1f}%)" for d in DOFS))


@pytest.fixture(scope="module")
def one():
    """One cushion, CI mesh, cosines up to x12 y3 (55 DOFs)."""
    ds, wall = _solve(1, CI_PANEL, OMEGA, n_x=12, n_y=3)
    print(f"\none cushion, CI mesh: {ds.attrs['n_wall_panels']} + {ds.attrs['n_lid_panels']} panels, "
          f"{ds.attrs['n_dofs']} DOFs, {len(OMEGA) + 1} frequencies: {wall:.1f} s "
          f"({'cache' if ds.attrs['cache_hit'] else 'solved'})")
    return ds


@pytest.fixture(scope="module")
def two():
    """Two cushions, CI mesh, cosines up to x6 y2 per cushion (45 DOFs)."""
    ds, wall = _solve(2, CI_PANEL, OMEGA_NF, n_x=6, n_y=2)
    print(f"\ntwo cushions, CI mesh: {ds.attrs['n_wall_panels']} + {ds.attrs['n_lid_panels']} panels, "
          f"{ds.attrs['n_dofs']} DOFs: {wall:.1f} s ({'cache' if ds.attrs['cache_hit'] else 'solved'})")
    return ds


# --------------------------------------------------------------------------- no BEM
@pytest.mark.parametrize("n_cushions, gm_l", [(1, 1.32), (2, 5.95)])
def test_particulars_reproduce_table_I(n_cushions, gm_l):
    p = cm.barge_particulars(cm.AcssBarge.pinkster_1998(n_cushions))
    assert p["displacement_m3"] == pytest.approx(0.130, rel=0.015)
    assert p["air_share"] == pytest.approx(0.62, abs=0.01)
    assert p["cushion_pressure_pa"] == pytest.approx(1000 * G * 0.05)
    assert p["gm_t_m"] == pytest.approx(0.11, rel=0.03)
    # One cushion: the walls' waterplane, the weight high up, the air-borne weight at the
    # inner water's centroid. Two: the pitched barge compresses the fore cushion and
    # expands the aft one (air spring in series with the inner water), as the paper says.
    assert p["gm_l_m"] == pytest.approx(gm_l, rel=0.01)


@pytest.mark.parametrize("n_cushions", [1, 2])
def test_mesh_lid_at_the_inner_level_and_normals_into_the_water(n_cushions):
    barge = cm.AcssBarge.pinkster_1998(n_cushions)
    bm = cm.barge_mesh(barge, CI_PANEL)
    c, n, a = bm.mesh.faces_centers, bm.mesh.faces_normals, bm.mesh.faces_areas
    lid = bm.lid_cushion >= 0
    assert bm.n_lid_panels == sum(nx * ny for nx, ny in bm.lid_grid)
    np.testing.assert_allclose(c[lid, 2], -barge.inner_level_m, atol=1e-12)
    np.testing.assert_allclose(n[lid], np.tile([0.0, 0.0, -1.0], (bm.n_lid_panels, 1)), atol=1e-12)
    for k, (x0, x1, y0, y1) in enumerate(barge.cushion_plans()):
        on = bm.lid_cushion == k
        assert a[on].sum() == pytest.approx((x1 - x0) * (y1 - y0), rel=1e-12)
        assert np.all((c[on, 0] > x0) & (c[on, 0] < x1) & (np.abs(c[on, 1]) < y1))
    # Closed by the calm water plane z = 0, the surface bounds the walls and the air below
    # z = 0: each divergence-theorem volume is the displacement only if every normal points
    # into the water.
    disp = cm.barge_particulars(barge)["displacement_m3"]
    for axis in range(3):
        assert np.sum(c[:, axis] * n[:, axis] * a) == pytest.approx(disp, rel=1e-12)
    # Both reflection symmetries kept (Capytaine then solves a quarter's blocks).
    assert bm.mesh.plane == "xOz" and bm.mesh.half.plane == "yOz"


@pytest.mark.parametrize("n_cushions", [1, 2])
def test_volume_bookkeeping_piston_is_the_lid_area_cosines_change_nothing(n_cushions):
    barge = cm.AcssBarge.pinkster_1998(n_cushions)
    bm = cm.barge_mesh(barge, CI_PANEL)
    modes = cm.mode_shapes(barge, bm, "fourier", n_x=9, n_y=4)
    rigid = ["Heave", "Roll", "Pitch"]
    dofs = rigid + [str(m) for m in modes.mode.values]
    v = cm.air_volume_change(barge, modes, dofs)
    for k, (name, (x0, x1, y0, y1)) in enumerate(zip(barge.cushion_names, barge.cushion_plans())):
        area = (x1 - x0) * (y1 - y0)
        col = dofs.index(f"{name}_piston")
        assert v[k, col] == pytest.approx(-area, rel=1e-12)       # water up 1 m: the air loses A_c
        assert v[k, dofs.index("Heave")] == pytest.approx(area, rel=1e-12)
        assert v[k, dofs.index("Pitch")] == pytest.approx(-area * (x0 + x1) / 2, abs=1e-12)
        own = modes.mode_cushion.values == k
        cos = own & ~((modes.order_x.values == 0) & (modes.order_y.values == 0))
        assert np.abs(v[k, len(rigid):][cos]).max() < 1e-13 * area
        assert np.all(v[k, len(rigid):][~own] == 0.0)              # another cushion's modes
    # Orthogonal on the panel centres (DCT-II), so rho g int f_i f_j dS is diagonal.
    f, a = modes.shape.values, modes.area.values
    gram = (f * a) @ f.T
    off = gram - np.diag(np.diag(gram))
    assert np.abs(off).max() < 1e-12 * np.diag(gram).max()
    # One DOF per panel: each changes the air volume by minus its own area.
    panels = cm.mode_shapes(barge, bm, "panels")
    vp = cm.air_volume_change(barge, panels, rigid + [str(m) for m in panels.mode.values])
    np.testing.assert_allclose(vp[:, 3:].sum(axis=0), -panels.area.values, rtol=1e-12)


def test_solved_dataset_holds_the_air_spring_of_the_volume_changes(one):
    k = float(one.air_spring.item())
    barge = cm.AcssBarge.pinkster_1998(1)
    area = float(one.cushion_area.item())
    assert k == pytest.approx(1.4 * (101325 + 490.5) / (area * 0.18))
    v = one.air_volume_change.values[0]
    np.testing.assert_allclose(one.air_stiffness.values, k * np.outer(v, v), rtol=1e-12)
    # The lid modes are massless; the mass matrix is the barge's alone.
    assert np.all(one.mass.sel(radiating_dof=one.mode.values).values == 0.0)
    assert one.mass.sel(influenced_dof="Heave", radiating_dof="Heave") == pytest.approx(
        cm.barge_particulars(barge)["mass_kg"])


# --------------------------------------------------------------------------- natural frequencies
def test_natural_frequencies_within_5_percent_of_table_I_one_cushion(one):
    f = _freqs(one)
    print("\none cushion, natural frequencies [rad/s] against Table I:")
    print(_row("CI mesh (0.125 m lid)", f, TABLE_I[1]))
    for d in DOFS:
        assert f[d] == pytest.approx(TABLE_I[1][d], rel=0.05), d
        assert f[d] == pytest.approx(CONVERGED[1][d], rel=0.02), d


def test_natural_frequencies_within_5_percent_of_table_I_two_cushions(one, two):
    f = _freqs(two)
    print("\ntwo cushions, natural frequencies [rad/s] against Table I:")
    print(_row("CI mesh (0.125 m lid)", f, TABLE_I[2]))
    print(_row("against the finest mesh", f, CONVERGED[2]))
    for d in DOFS:
        assert f[d] == pytest.approx(TABLE_I[2][d], rel=0.05), d
        assert f[d] == pytest.approx(CONVERGED[2][d], rel=0.02), d
    # The bulkhead's pressure difference stiffens pitch (Table I: 4.33 -> 4.97 rad/s)
    # and leaves heave alone.
    f1 = _freqs(one)
    assert f["Pitch"] / f1["Pitch"] == pytest.approx(4.97 / 4.33, rel=0.03)
    assert f["Heave"] == pytest.approx(f1["Heave"], rel=0.01)


def test_convergence_in_lid_panels_and_number_of_modes(one):
    print("\none cushion, against the lid panels (cosines up to x12 y2; depth panels at half the lid's):")
    rows = {}
    for panel in (0.19, CI_PANEL, 0.095):
        ds, wall = _solve(1, panel, OMEGA_NF, n_x=12, n_y=2)
        rows[panel] = _freqs(ds)
        print(_row(f"{panel} m: {ds.attrs['n_wall_panels']}+{ds.attrs['n_lid_panels']} panels, {wall:.1f} s",
                   rows[panel], CONVERGED[1]))
    print("  (percentages against the finest mesh of the benchmark, 0.04 m lid, 3 584 panels)")
    print("one cushion, CI mesh, against the number of modes (one solve, truncated):")
    full = _freqs(one)
    by_modes = {}
    for mx, my in ((0, 0), (2, 0), (4, 0), (4, 1), (8, 2), (12, 3)):
        sub = cm.select_modes(one, mx, my)
        by_modes[(mx, my)] = _freqs(sub)
        print(_row(f"x <= {mx}, y <= {my}: {sub.attrs['n_dofs']} DOFs", by_modes[(mx, my)], full))
    for d in DOFS:
        # The CI lid is within 1.5 % of the 0.095 m lid and 2 % of the finest.
        assert rows[CI_PANEL][d] == pytest.approx(rows[0.095][d], rel=0.015), d
        assert rows[CI_PANEL][d] == pytest.approx(CONVERGED[1][d], rel=0.02), d
        # Eight x orders and two y orders are converged to 0.3 %.
        assert by_modes[(8, 2)][d] == pytest.approx(full[d], rel=0.003), d
    # The piston alone misses the sloshing that pitch and heave drive: both about 2 % high.
    assert by_modes[(0, 0)]["Pitch"] > 1.01 * full["Pitch"]
    assert by_modes[(0, 0)]["Heave"] > 1.01 * full["Heave"]
    # Nearly monotone from the coarse lid to the fine one.
    assert rows[0.19]["Heave"] > rows[CI_PANEL]["Heave"] > rows[0.095]["Heave"]


def test_reduction_rigid_inner_surface_puts_heave_far_too_high(one):
    rigid = cm.without_modes(one)
    assert list(rigid.radiating_dof.values) == list(DOFS)
    xr.testing.assert_equal(rigid.added_mass, one.added_mass.sel(influenced_dof=list(DOFS),
                                                                 radiating_dof=list(DOFS)))
    f, fr = _freqs(one), _freqs(rigid)
    nf = cm.natural_frequencies(rigid)
    print(f"\nrigid inner surface (the lid modes switched off): heave {fr['Heave']:.2f} rad/s, "
          f"{fr['Heave'] / f['Heave']:.1f} x its frequency with the modes ({f['Heave']:.3f}) and "
          f"{fr['Heave'] / TABLE_I[1]['Heave']:.1f} x Table I's; roll {fr['Roll']:.3f}, pitch {fr['Pitch']:.3f} "
          f"({100 * (fr['Roll'] / f['Roll'] - 1):+.1f}%, {100 * (fr['Pitch'] / f['Pitch'] - 1):+.1f}%)")
    # Heave on the closed air spring over flat water: kappa (p_a + p_c) A_c^2 / V_c against
    # the barge and the walls' added mass at infinite frequency (it lies far above the BEM data).
    barge = cm.AcssBarge.pinkster_1998(1)
    area = float(one.cushion_area.item())
    walls = cm.barge_particulars(barge)["wall_volume_m3"] / barge.draft_m
    c33 = 1000 * G * walls + float(one.air_spring.item()) * area**2
    m33 = float(one.mass.sel(influenced_dof="Heave", radiating_dof="Heave")
                + one.added_mass_inf.sel(influenced_dof="Heave", radiating_dof="Heave"))
    assert not bool(nf.in_bem_range.sel(rigid_dof="Heave"))
    assert fr["Heave"] == pytest.approx(np.sqrt(c33 / m33), rel=1e-9)
    assert fr["Heave"] > 15 * TABLE_I[1]["Heave"]        # about 90 rad/s against 5.00
    # Roll and pitch change the cushion volume of one cushion by nothing: the rigid surface
    # moves them by a few per cent only.
    for d in ("Roll", "Pitch"):
        assert fr[d] == pytest.approx(f[d], rel=0.05)


def test_complete_cosine_basis_equals_one_dof_per_panel():
    """The same space of lid motions in two bases: the same natural frequencies."""
    barge = cm.AcssBarge.pinkster_1998(1)
    nx, ny = cm.barge_mesh(barge, 0.19).lid_grid[0]
    omega = np.arange(2.5, 5.51, 0.5)
    fourier, _ = _solve(1, 0.19, omega, n_x=nx - 1, n_y=ny - 1)
    panels, _ = _solve(1, 0.19, omega, basis="panels")
    assert fourier.attrs["n_dofs"] == panels.attrs["n_dofs"] == 3 + nx * ny
    ff, fp = _freqs(fourier), _freqs(panels)
    for d in DOFS:
        assert fp[d] == pytest.approx(ff[d], rel=1e-6), d
    # And the rigid-body coefficients are those of the same BEM problems.
    np.testing.assert_allclose(panels.added_mass.sel(influenced_dof="Heave", radiating_dof="Heave"),
                               fourier.added_mass.sel(influenced_dof="Heave", radiating_dof="Heave"),
                               rtol=1e-10)


# --------------------------------------------------------------------------- responses
def test_long_waves_the_barge_and_its_inner_water_follow_the_wave(one):
    r = cm.frequency_domain(one, [1.0])
    assert set(r.rigid_dof.values) == set(DOFS) and r.sizes["dof"] == one.attrs["n_dofs"]
    head = r.rao.sel(wave_direction=cm.HEAD_SEAS).isel(omega=0)
    beam = r.rao.sel(wave_direction=cm.BEAM_SEAS).isel(omega=0)
    k = 1.0**2 / G
    # The hydrostatics assembled here against Capytaine's Froude-Krylov forces on the walls
    # and on every lid mode: in a long wave all of them must follow the water.
    assert abs(head.sel(dof="Heave")) == pytest.approx(1.0, abs=0.01)
    assert abs(head.sel(dof="cushion_piston")) == pytest.approx(1.0, abs=0.01)
    assert abs(head.sel(dof="Pitch")) / k == pytest.approx(1.0, abs=0.02)     # the wave slope
    assert abs(beam.sel(dof="Heave")) == pytest.approx(1.0, abs=0.01)
    assert abs(beam.sel(dof="cushion_piston")) == pytest.approx(1.0, abs=0.01)
    assert abs(head.sel(dof="Roll")) < 1e-6 and abs(beam.sel(dof="Pitch")) < 1e-6
    assert float(r.cushion_pressure_nondim.sel(wave_direction=cm.HEAD_SEAS).max()) < 0.01


def _minimum_near(w, p, target, width):
    near = np.abs(w - target) < width * target
    i = np.flatnonzero(near)[np.argmin(p[near])]
    assert 0 < i < len(w) - 1 and p[i] < p[i - 1] and p[i] < p[i + 1], "no minimum inside the window"
    return i


def test_cushion_pressure_rao_zero_where_the_wavelength_is_the_cushion_length(one):
    w = np.linspace(3.0, 7.5, 451)
    length = 2 * cm.AcssBarge.pinkster_1998(1).inner_half_length_m
    print("\nhead-sea cushion pressure |p_c|/(rho g) per wave amplitude, its minima:")
    for label, held, tol in (("free floating", (), 0.05), ("captive", DOFS, 0.02)):
        r = cm.response(one, w, held=held)
        head = r.cushion_pressure_nondim.sel(wave_direction=cm.HEAD_SEAS, cushion="cushion").values
        peak = head.max()
        for ratio in (1, 2):
            target = np.sqrt(2 * np.pi * G * ratio / length)        # wavelength = cushion length / ratio
            i = _minimum_near(w, head, target, 0.06)
            print(f"  {label}, wavelength = cushion length/{ratio} at {target:.3f} rad/s: minimum "
                  f"{head[i]:.5f} at {w[i]:.3f} rad/s ({100 * (w[i] / target - 1):+.1f}%); peak {peak:.4f}")
            # The captive barge's inner water sees the wave alone; the free barge's motions
            # move the first zero down a little (to 4.82 rad/s on the CI mesh).
            assert w[i] == pytest.approx(target, rel=tol)
            assert head[i] < 0.05 * peak
        if held:
            assert np.all(r.rao.sel(dof=list(DOFS)).values == 0)
    # In beam seas the cushion is 0.66 m wide: no zero near 5 rad/s, the pressure is near its peak.
    beam = cm.response(one, w).cushion_pressure_nondim.sel(wave_direction=cm.BEAM_SEAS,
                                                            cushion="cushion").values
    assert beam[np.argmin(np.abs(w - 5.0))] > 0.5 * beam.max()


# --------------------------------------------------------------------------- plumbing
def test_bem_cache_hit_skips_the_solve_and_the_modes_enter_the_key(tmp_path, monkeypatch):
    barge = cm.AcssBarge.pinkster_1998(1)
    omega = [3.0, 4.0]
    first = cm.solve_cushion_modes(barge, omega, 0.19, n_x=2, n_y=1, cache=tmp_path)
    assert first.attrs["cache_hit"] == 0 and len(list(tmp_path.glob("*.nc"))) == 1

    def refuse(*args, **kwargs):
        raise AssertionError("Capytaine called on a cache hit")

    monkeypatch.setattr(cm, "_bem_raw", refuse)
    again = cm.solve_cushion_modes(barge, omega, 0.19, n_x=2, n_y=1, cache=tmp_path)
    assert again.attrs["cache_hit"] == 1 and again.attrs["solve_time_s"] == 0.0
    xr.testing.assert_allclose(again.added_mass, first.added_mass)
    xr.testing.assert_allclose(again.excitation, first.excitation)
    # Another mass distribution reuses the BEM (it does not enter the potentials) ...
    heavier = cm.solve_cushion_modes(cm.AcssBarge.pinkster_1998(1, air_height_m=0.20), omega, 0.19,
                                     n_x=2, n_y=1, cache=tmp_path)
    assert heavier.attrs["cache_hit"] == 1
    # ... other modes do not.
    with pytest.raises(AssertionError, match="cache hit"):
        cm.solve_cushion_modes(barge, omega, 0.19, n_x=3, n_y=1, cache=tmp_path)


def test_bad_input_is_refused():
    barge = cm.AcssBarge.pinkster_1998(1)
    bm = cm.barge_mesh(barge, 0.19)
    nx, ny = bm.lid_grid[0]
    with pytest.raises(ValueError, match="at most n_x"):
        cm.mode_shapes(barge, bm, "fourier", n_x=nx, n_y=0)
    with pytest.raises(ValueError, match="resolves"):
        cm.solve_cushion_modes(barge, [3.0, 9.0], 0.19)
    with pytest.raises(ValueError, match="n_cushions"):
        cm.AcssBarge.pinkster_1998(3)
    with pytest.raises(ValueError, match="above the draft"):
        cm.AcssBarge(inner_level_m=0.2)
    with pytest.raises(ValueError, match="rigid_dofs"):
        cm.solve_cushion_modes(barge, [3.0], 0.19, rigid_dofs=("Yaw",))
