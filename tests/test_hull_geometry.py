"""Hull geometry: section tables of every hull kind against closed forms, and the nonlinear restoring.

The reference is the box in closed form (:func:`box_restoring`): the same small-angle
strip model as :func:`ses_sim.hydro.geometry.restoring` (vertical sections, the
buoyancy's shift when they tilt), integrated exactly along the hull.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.polynomial import Polynomial

from ses_sim.config import with_value
from ses_sim.hydro import geometry as geo
from ses_sim.hull_geometry import section_table
from ses_sim.subsystems.hydrostatics import hull_buoyancy

RHO, G = 1025.0, 9.81
L, B, T, TOP, X_AFT = 35.0, 0.56, 0.70, 1.5, -17.5


def box_restoring(heave, trim, zeta=0.0, n_hulls=2):
    """Force and moment of the box hulls under a level ``zeta``, in closed form (polynomials in x)."""
    x = Polynomial([0.0, 1.0])
    level = zeta - heave + trim * x                     # local water level w(x) in hull axes
    depth = level + T
    a, b = depth.coef[0], depth.coef[1] if depth.coef.size > 1 else 0.0
    lo, hi = X_AFT, X_AFT + L
    if b != 0.0:
        xz = -a / b
        lo, hi = (max(lo, xz), hi) if b > 0 else (lo, min(hi, xz))
    elif a <= 0.0:
        return 0.0, 0.0
    if hi <= lo:
        return 0.0, 0.0
    scale = RHO * G * n_hulls * B
    force = (depth + 0.5 * trim**2 * level).integ()
    moment = (x * depth + trim * 0.5 * (level**2 - T**2) + 0.5 * trim**2 * x * level).integ()
    return scale * (force(hi) - force(lo)), -scale * (moment(hi) - moment(lo))


def closed_box_mesh(nx=24, ny=4, nz=8):
    """The box hull as a closed, outward-oriented quad mesh (vertices, faces), via Capytaine."""
    cpt = pytest.importorskip("capytaine")
    m = cpt.mesh_parallelepiped(size=(L, B, T + TOP), center=(X_AFT + L / 2, 0.0, (TOP - T) / 2),
                                resolution=(nx, ny, nz)).merged()
    return np.asarray(m.vertices), np.asarray(m.faces)


@pytest.mark.parametrize("heave, trim", [(0.0, 0.0), (0.1, 0.01), (-0.4, -0.02), (-1.0, 0.0)])
def test_immersed_box_of_every_kind_is_the_closed_form(heave, trim):
    """Fully immersed, a box's section area is linear in x: the force is exact for every kind; the moment's
    integrand is quadratic in x, so the midpoint sum is low by (Δx/L)² of its trim part (the stated error)."""
    reference = box_restoring(heave, trim)
    n = 16
    tables = {"box": geo.box_table(L, B, T, X_AFT, TOP, n),
              "sections": geo.sections_table([X_AFT, X_AFT + L], [-T, TOP], [[B / 2, B / 2]] * 2, n),
              "mesh": geo.mesh_table(*closed_box_mesh(), n_stations=n)}
    # the moment's integrand has x² coefficient trim + trim³: the midpoint sum misses (L³/12n²) of it
    trim_part = RHO * G * 2 * B * (trim + trim**3) * L**3 / 12
    for kind, table in tables.items():
        f, m, _ = geo.restoring(table, heave, trim, 0.0, RHO, G)
        assert f == pytest.approx(reference[0], rel=1e-11), kind
        assert m == pytest.approx(reference[1] + trim_part / n**2, rel=1e-9, abs=1e-6), kind


def test_the_tilt_of_the_sections_is_in_the_moment():
    """The ``z5 Q`` term (the V z_B part of C55) and the z5² terms are there: without them the moment differs."""
    f, m, _ = geo.restoring(geo.box_table(L, B, T, X_AFT, TOP, 400), 0.1, 0.01, 0.0, RHO, G)
    x = np.linspace(X_AFT, X_AFT + L, 200001)
    without_tilt = -RHO * G * 2 * B * np.trapezoid(x * (T - 0.1 + 0.01 * x), x)
    assert abs(m / without_tilt - 1) > 1e-3 and m == pytest.approx(box_restoring(0.1, 0.01)[1], rel=1e-5)


def test_an_emerging_keel_converges_at_second_order_in_the_stations():
    """Trimmed until the keel leaves the water aft: the midpoint sum converges to the closed form as 1/n²."""
    heave, trim = 0.0, 0.05                             # the keel emerges aft of x = -14 m
    exact = box_restoring(heave, trim)
    errors = []
    mesh = closed_box_mesh()
    for n in (10, 20, 40, 80):
        f, m, _ = geo.restoring(geo.box_table(L, B, T, X_AFT, TOP, n), heave, trim, 0.0, RHO, G)
        errors.append(max(abs(f / exact[0] - 1), abs(m / exact[1] - 1)))
        # the box as a mesh, cut into the same slices, is the same table
        assert geo.restoring(geo.mesh_table(*mesh, n_stations=n), heave, trim)[:2] == pytest.approx(
            geo.restoring(geo.box_table(L, B, T, X_AFT, TOP, n), heave, trim)[:2], rel=1e-11)
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert errors[-1] < 1e-3 and np.all(orders > 1.6), (errors, orders)


def test_a_box_out_of_the_water_carries_nothing_and_a_drowned_one_its_whole_volume():
    table = geo.box_table(L, B, T, X_AFT, TOP, 16)
    assert geo.restoring(table, T + 0.01, 0.0)[:2] == (0.0, 0.0)
    assert geo.restoring(table, 5.0, 0.02)[:2] == (0.0, 0.0)
    f, m, _ = geo.restoring(table, -(TOP + 3.0), 0.0, 0.0, RHO, G)
    assert f == pytest.approx(RHO * G * 2 * L * B * (T + TOP), rel=1e-12) and m == pytest.approx(0.0, abs=1e-6)
    # between the two, at zero trim, the buoyancy is rho g V of the clipped box
    for heave in (0.3, -0.9):
        assert geo.restoring(table, heave, 0.0, 0.0, RHO, G)[0] == pytest.approx(
            RHO * G * 2 * L * B * (T - heave), rel=1e-12)


def test_the_force_is_the_gradient_of_the_potential():
    """Force and moment are −∂U/∂z3 and −∂U/∂z5 (what makes a free decay conserve energy), for a curved hull too."""
    table = geo.wigley_table(L, B, T, X_AFT, TOP, 30)
    zeta = 0.2 * np.sin(0.3 * table.x_m)
    for heave, trim in ((0.1, 0.01), (0.5, -0.03), (-0.3, 0.02)):
        f, m, _ = geo.restoring(table, heave, trim, zeta)
        h = 1e-6
        dz3 = (geo.restoring(table, heave + h, trim, zeta)[2] - geo.restoring(table, heave - h, trim, zeta)[2]) / (2 * h)
        dz5 = (geo.restoring(table, heave, trim + h, zeta)[2] - geo.restoring(table, heave, trim - h, zeta)[2]) / (2 * h)
        assert f == pytest.approx(-dz3, rel=1e-6) and m == pytest.approx(-dz5, rel=1e-6)


def test_wigley_volume_and_waterplane_converge_to_the_closed_form():
    errors = []
    for n in (10, 20, 40):
        hs = geo.hydrostatics(geo.wigley_table(L, B, T, X_AFT, TOP, n, dz_m=T / 40), 0.0, 0.0)
        errors.append([hs["displaced_volume"] / (2 * 4 / 9 * L * B * T) - 1,
                       hs["waterplane_area"] / (2 * 2 / 3 * L * B) - 1,
                       hs["waterplane_x2_moment"] / (2 * B * L**3 / 30) - 1])
    errors = np.abs(np.array(errors))
    assert np.all(errors[-1] < 2e-3), errors
    # the midpoint rule along the hull: a quarter of the error per halving of the slices
    assert np.all(errors[:-1, 1] / errors[1:, 1] > 3.5), errors


def test_wigley_stiffness_against_capytaine_hydrostatics_of_the_same_mesh():
    """C33 and C55 of the Wigley table against Capytaine's own hydrostatics of the Wigley mesh."""
    cpt = pytest.importorskip("capytaine")
    from ses_sim.hydro.mesh import wigley_demihull_mesh

    mesh = wigley_demihull_mesh(L, B, T, 0.25)
    body = cpt.FloatingBody(mesh=mesh, dofs=cpt.rigid_body_dofs(rotation_center=(0, 0, 0)), center_of_mass=(0, 0, 0))
    theirs = np.asarray(body.compute_hydrostatic_stiffness(rho=RHO, g=G))
    ours = geo.hydrostatics(geo.wigley_table(L, B, T, -L / 2, TOP, 80), 0.0, 0.0, RHO, G)["stiffness"] / 2
    assert ours[0, 0] == pytest.approx(theirs[2, 2], rel=5e-3)
    assert ours[1, 1] == pytest.approx(theirs[4, 4], rel=5e-3)


def test_a_sectioned_hull_matches_the_form_it_was_lofted_from():
    """An offset table of the Wigley form (41 stations, 12 waterlines) against the form itself."""
    xs = np.linspace(-L / 2, L / 2, 41)
    zs = np.concatenate([np.linspace(-T, 0.0, 11), [TOP]])
    y = geo.wigley_half_breadth(xs[:, None], zs[None, :], L, B, T)
    sections = geo.sections_table(xs, zs, y, 60, dz_m=T / 40)
    exact = geo.hydrostatics(geo.wigley_table(L, B, T, -L / 2, TOP, 60, dz_m=T / 40), 0.0, 0.0)
    ours = geo.hydrostatics(sections, 0.0, 0.0)
    # linear between offsets: within a few per mille of the form at this table's spacing
    assert ours["displaced_volume"] == pytest.approx(exact["displaced_volume"], rel=5e-3)
    assert ours["waterplane_area"] == pytest.approx(exact["waterplane_area"], rel=1e-3)


def test_the_vessel_equilibrium_reads_the_section_table(ses35):
    """The ses35 equilibrium buoyancy is the box's closed form, for the box and for the same box as sections."""
    as_sections = with_value(with_value(ses35, "hull", {"kind": "sections", "spacing_m": ses35.hull.spacing_m,
                                                         "sections": {"x_m": [X_AFT, X_AFT + L], "z_m": [-T, 1.512],
                                                                      "half_breadth_m": [[B / 2, B / 2]] * 2}},
                                        "test"), "hydro.enabled", True, "test")
    for vessel in (ses35, as_sections):
        f, m = hull_buoyancy(vessel, 0.1, 0.0)
        assert (f, m) == pytest.approx(box_restoring(0.1, 0.0), rel=1e-11, abs=1e-6)
    assert section_table(as_sections).kind == "sections"


# --- the nonlinear restoring in the time loop ---------------------------------------
@pytest.fixture(scope="module")
def nonlinear_ses35():
    from conftest import modified_ses35

    from ses_sim.equilibrium import equilibrium_of

    vessel = modified_ses35(hull={"restoring": "nonlinear"})
    return vessel, equilibrium_of(vessel)


def test_the_kernel_gives_the_clipped_box_in_and_out_of_the_water(nonlinear_ses35):
    """The generated right-hand side's hull force at large heave, with the water level at every station,
    against the closed form: exact at zero trim (hull fully out of the water included), to the midpoint
    sum's stated error at a trim."""
    from ses_sim.model import evaluate_at
    from ses_sim.subsystems.hydrostatics import STATION_WAVE

    vessel, eq = nonlinear_ses35
    model, layout = eq.model, eq.model.layout
    stations = section_table(vessel).x_m
    z3_eq = eq.heave_m
    for heave, pitch, zeta in ((0.5, 0.0, 0.0), (1.0, 0.0, 0.0), (-0.8, 0.0, 0.2), (-0.2, 0.0, -0.1),
                               (0.3, 0.02, 0.0), (0.75, 0.0, 0.0)):
        y = eq.state()
        y[layout.state("heave")], y[layout.state("pitch")] = heave, pitch
        wave = {f"{STATION_WAVE}{i}": zeta for i in range(stations.size)}
        _, o = evaluate_at(model, y, wave)
        f, m = box_restoring(z3_eq + heave, eq.trim_rad + pitch, zeta)
        assert model.output(o, "f_hydrostatic_heave") == pytest.approx(f, rel=1e-9, abs=1e-6)
        trim = eq.trim_rad + pitch
        midpoint_error = RHO * G * 2 * B * (trim + trim**3) * L**3 / 12 / stations.size**2
        assert model.output(o, "f_hydrostatic_pitch") == pytest.approx(m + midpoint_error, rel=1e-8, abs=1e-3)
    assert f == 0.0                                      # the last case: the hulls clear of the water


def test_the_kernel_reads_each_station_s_own_wave(nonlinear_ses35):
    """A wave crest over the bow and a trough aft (and the reverse): the kernel's force and moment are the
    station sum of :func:`ses_sim.hydro.geometry.restoring` with each station's own elevation, and its
    departure channel is the force less its linearisation (F0 + ρ g Σ b_i δw_i)."""
    from ses_sim.model import evaluate_at
    from ses_sim.subsystems.hydrostatics import STATION_WAVE

    vessel, eq = nonlinear_ses35
    model, layout, table = eq.model, eq.model.layout, section_table(vessel)
    for amplitude, k in ((0.6, 0.15), (-0.9, 0.3)):
        zeta = amplitude * np.sin(k * table.x_m)
        y = eq.state()
        y[layout.state("heave")], y[layout.state("pitch")] = 0.2, -0.01
        _, o = evaluate_at(model, y, {f"{STATION_WAVE}{i}": z for i, z in enumerate(zeta)})
        f, m, _ = geo.restoring(table, eq.heave_m + 0.2, eq.trim_rad - 0.01, zeta, RHO, G)
        assert model.output(o, "f_hydrostatic_heave") == pytest.approx(f, rel=1e-10)
        assert model.output(o, "f_hydrostatic_pitch") == pytest.approx(m, rel=1e-10)
        b = geo.waterline_breadth(table, eq.heave_m, eq.trim_rad)
        linear = eq.output("f_hydrostatic_heave") + RHO * G * table.n_hulls * table.slice_m * np.sum(
            b * (zeta - 0.2 - 0.01 * table.x_m))
        assert model.output(o, "f_hydrostatic_nonlinear") == pytest.approx(f - linear, rel=1e-8)


@pytest.mark.parametrize("name, speed_kn", [("ses35", 50.0), ("ses35w", 30.0)])
def test_small_waves_reproduce_the_linear_run(name, speed_kn):
    """At small amplitude the nonlinear restoring (with the excitation less its Froude–Krylov part) is the
    linear model again: heave, pitch and cushion pressure within 0.5 % RMS, for the box and for the
    Wigley hulls (whose breadth changes with the level, so the Froude–Krylov part must be taken at rest).

    ses35w at 30 kn: at 50 kn the Munk moment leaves it a pitch mode of about 110 s, nearly neutral, and
    at rest the hull mode is barely damped; either way the free transient the ramp leaves, moved by the
    table's C55 (0.16 % above the BEM mesh's), is a visible part of a 40 s run (0.5-1 %).
    """
    from ses_sim.config import load_vessel
    from ses_sim.run import RunOptions, simulate
    from ses_sim.waves import regular

    vessel = with_value(load_vessel(name), "operation.speed_kn", speed_kn, "test")
    options = RunOptions(duration_s=40.0, ramp_s=10.0, progress=False, keep_traces=True)
    sea = regular(0.1, 6.0)
    traces = {mode: simulate(with_value(vessel, "hull.restoring", mode, "test"), sea, options).traces
              for mode in ("linear", "nonlinear")}
    settled = traces["linear"].time.values > 20.0
    for channel in ("heave", "pitch", "p_cushion"):
        lin, nl = (traces[m][channel].values[settled] for m in ("linear", "nonlinear"))
        rms = np.sqrt(np.mean((lin - lin.mean()) ** 2))
        assert np.sqrt(np.mean((nl - lin) ** 2)) <= 5e-3 * rms, channel
    # the departure from the linearisation is second order: tiny against the buoyancy change
    departure = np.abs(traces["nonlinear"]["f_hydrostatic_nonlinear"].values).max()
    swing = np.ptp(traces["nonlinear"]["f_hydrostatic_heave"].values[settled])
    assert departure < 1e-3 * swing


def test_a_free_decay_out_of_the_water_conserves_energy(ses35):
    """Calm water, no memory, no air (the rigid body and the hull only): dropped from 1 m above its rest, so
    the keels leave the water, the craft's kinetic, gravity and buoyancy energy stays constant."""
    from scipy.integrate import solve_ivp

    from ses_sim.assembly import Layout
    from ses_sim.model import CraftModel, evaluate_at
    from ses_sim.subsystems.hydrostatics import Hydrostatics
    from ses_sim.subsystems.rigid_body import RigidBody

    vessel = with_value(with_value(with_value(ses35, "hull.restoring", "nonlinear", "test"), "mass.mass_kg", 40e3,
                                   "test"), "mass.zg_m", 0.5, "test")
    layout = Layout([RigidBody(vessel), Hydrostatics(vessel)])
    model = CraftModel(vessel, layout, layout.default_parameters())
    table, m = section_table(vessel), vessel.mass.mass_kg
    inertia = m * (vessel.mass.kyy_m**2 + vessel.mass.zg_m**2)
    g = vessel.environment.g_m_s2

    def energy(y):
        z3, z5, v3, v5 = y
        hull = geo.restoring(table, z3, z5, 0.0, RHO, G)[2]
        return 0.5 * m * v3**2 + 0.5 * inertia * v5**2 + m * g * z3 - 0.5 * m * g * vessel.mass.zg_m * z5**2 + hull

    sol = solve_ivp(lambda t, y: evaluate_at(model, y)[0], (0.0, 20.0), [1.0, 0.02, 0.0, 0.0], method="DOP853",
                    rtol=1e-11, atol=1e-12, max_step=0.01)
    e = np.array([energy(y) for y in sol.y.T])
    heave = sol.y[0]
    assert heave.max() > T and heave.min() < 0.0        # out of the water and back in, more than once
    assert np.sum(np.diff(np.sign(heave - T)) != 0) >= 4
    exchanged = m * g * (heave.max() - heave.min())
    assert np.max(np.abs(e - e[0])) < 1e-7 * exchanged


# --- a hull from a mesh file, through the command line --------------------------------
def _write_box_stl(path, beam=B, flip=False, drop_face=False):
    meshio = pytest.importorskip("meshio")
    vertices, faces = closed_box_mesh()
    vertices = vertices.copy()
    vertices[:, 1] *= beam / B
    tri = geo.triangles_of(vertices, faces)
    if flip:
        tri = tri[:, ::-1]
    if drop_face:
        tri = tri[1:]
    meshio.write_points_cells(str(path), vertices, [("triangle", tri)], file_format="stl")
    return path


def _mesh_vessel(tmp_path, stl_name, beam=B):
    import tomli_w
    from conftest import ses35_dict
    from importlib import resources

    d = ses35_dict()
    d["hull"] = {"kind": "mesh", "mesh_file": stl_name, "spacing_m": 8.0 + beam}
    d["hydro"]["file"] = str(resources.files("ses_sim.vessels") / "ses35.hydro.nc")
    path = tmp_path / "meshed.toml"
    path.write_text(tomli_w.dumps(d))
    return path


def test_a_box_hull_from_an_stl_file_runs_like_the_box(tmp_path, ses35):
    """The ses35 box as a closed STL mesh: same equilibrium, and the shipped box hydro file passes its check."""
    from conftest import ses_sim_cli

    from ses_sim.config import load_vessel
    from ses_sim.equilibrium import equilibrium_of

    _write_box_stl(tmp_path / "hull.stl")
    vessel = load_vessel(_mesh_vessel(tmp_path, "hull.stl"))
    meshed, box = equilibrium_of(vessel), equilibrium_of(ses35)
    assert meshed.heave_m == pytest.approx(box.heave_m, abs=1e-9)
    assert meshed.p_cushion_pa == pytest.approx(box.p_cushion_pa, rel=1e-9)
    r = ses_sim_cli("run", str(tmp_path / "meshed.toml"), "--duration", "2", "--out", str(tmp_path / "m.mcap"))
    assert r.returncode == 0, r.stderr


def test_a_mesh_file_rewritten_in_place_is_a_new_equilibrium(tmp_path, fresh_setup_cache, monkeypatch):
    """The vessel file names the mesh, it does not hold it: the equilibrium kept for it (in the process and on
    disk) is keyed by the file's content too."""
    from ses_sim import equilibrium
    from ses_sim.config import load_vessel

    _write_box_stl(tmp_path / "hull.stl")
    wide = equilibrium.equilibrium_of(load_vessel(_mesh_vessel(tmp_path, "hull.stl")))
    _write_box_stl(tmp_path / "hull.stl", beam=0.8 * B)  # the same path, a narrower hull
    narrow = equilibrium.equilibrium_of(load_vessel(_mesh_vessel(tmp_path, "hull.stl")))
    monkeypatch.setattr(equilibrium, "_SOLVED", {})  # and in a fresh process, from disk
    again = equilibrium.equilibrium_of(load_vessel(_mesh_vessel(tmp_path, "hull.stl")))
    assert narrow.heave_m < wide.heave_m - 1e-3  # it sinks deeper
    assert again.heave_m == narrow.heave_m


@pytest.mark.parametrize("fault, expected", [
    (dict(flip=True), "normals point into the hull"),
    (dict(drop_face=True), "the mesh is not closed"),
    (dict(beam=0.7), "displaced volume"),
])
def test_a_bad_hull_mesh_or_a_mismatched_hydro_file_is_one_line_and_exit_2(tmp_path, fault, expected):
    from conftest import ses_sim_cli

    beam = fault.get("beam", B)
    _write_box_stl(tmp_path / "hull.stl", **fault)
    r = ses_sim_cli("run", str(_mesh_vessel(tmp_path, "hull.stl", beam)), "--duration", "2",
                    "--out", str(tmp_path / "m.mcap"))
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert expected in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_the_linear_model_of_the_nonlinear_restoring_is_the_linear_model(ses35):
    """The frequency-domain model linearises the nonlinear kernel with the same reduced excitation: its RAOs
    are those of the linear restoring within 0.5 % of each peak (the table's C55 against the BEM mesh's)."""
    from ses_sim.hydro.complex_values import merge_complex
    from ses_sim.analysis.linear import linear_rao

    omega = np.linspace(0.3, 1.0, 12)
    linear = merge_complex(linear_rao(ses35, omega))
    nonlinear = merge_complex(linear_rao(with_value(ses35, "hull.restoring", "nonlinear", "test"), omega))
    for channel in ("heave", "pitch", "p_cushion"):
        peak = float(np.abs(linear[channel]).max())
        assert float(np.abs(nonlinear[channel] - linear[channel]).max()) <= 5e-3 * peak, channel


def test_a_curved_closed_mesh_is_cut_into_its_sections():
    """A closed horizontal circular cylinder (sloped segments in every cut): the area below each level against
    the circular segment, to the polygon's own error."""
    cpt = pytest.importorskip("capytaine")
    radius, centre_z, n_theta = 0.5, -0.2, 128
    m = cpt.mesh_horizontal_cylinder(length=10.0, radius=radius, center=(0.0, 0.0, centre_z),
                                     resolution=(4, n_theta, 8)).merged()
    table = geo.mesh_table(np.asarray(m.vertices), np.asarray(m.faces), n_stations=8, dz_m=0.05)
    h = np.clip(table.z_m - (centre_z - radius), 0.0, 2 * radius)        # depth of water over the bottom
    segment = radius**2 * np.arccos(1 - h / radius) - (radius - h) * np.sqrt(np.maximum(2 * radius * h - h**2, 0.0))
    polygon_error = (2 * np.pi / n_theta) ** 2 / 6                        # an inscribed polygon's area deficit
    for row in table.area_m2:
        np.testing.assert_allclose(row, segment, atol=1.5 * polygon_error * np.pi * radius**2)
    assert table.area_m2[0, -1] == pytest.approx(np.pi * radius**2, rel=1.5 * polygon_error)
