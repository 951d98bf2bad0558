"""Seal and fan physics of the assembled right-hand side against hand-computed values.

What is tested
--------------
Each test evaluates the whole generated right-hand side (:func:`ses_sim.model.evaluate_at`)
of a ses35 variant at a chosen state and wave row, and compares its channels and
state derivatives with values computed *here*, from the formulas of
``docs/model.md`` and the numbers of the vessel config, without calling any of the
library's kernels (``ses_sim.seals.finger``, ``ses_sim.seals.bag``, ``ses_sim.plenum``, the subsystem
stages). Only the equilibrium entries (``z3_eq``, ``z5_eq``, the inner-water
depression) are taken from the model: they define the operating point, not the
physics under test.

1. Bow finger seal, bend-back: with the water ``i`` above the finger tips the
   cushion's forward end moves to ``x_fwd = x_edge + i cot(tau)``; footprint
   ``b (x_fwd - x_aft)``, centroid ``(x_fwd + x_aft)/2``, lift ``p_c A`` and pitch
   moment ``-p_c A x_c`` (bow down +); the leakage gap is ``max(edge above water, 0)``
   and no air leaks under immersed fingers (also in ``d m_c/dt``).
2. Stern simple bag, contact: immersion ``i`` gives a contact length
   ``min(i cot(beta), max_contact)`` and a force ``p_bag b contact`` on the hull at the
   bag edge (moment ``-F x_edge``), which reaches the rigid-body accelerations.
3. Tabulated fan: the flow is interpolated linearly in the pressure rise between
   the table points and extrapolated linearly beyond both ends (backflow past stall
   carries the fed plenum's air).
4. A bag fan drawing from the cushion: pressure rise ``p_bag - p_c``; the fan
   pressure scales with the inlet density (``Q = Q_rated(dp rho_a / rho_c)``); its mass
   flow ``rho_c Q`` leaves the cushion and enters the bag.
5. Fan laws for ``rpm_ratio = n != 1``: ``Q(p) = n Q_rated(p / n^2)``.

Why
---
These pieces are nonlinear switches and scalings (a cotangent, a cap, a segment
search, two ratios) that a refactor can drop or mis-scale without any conservation
test noticing: the air budget closes just as well with a wrong fan curve. Every
assertion is an exact formula, so each test fails if its piece of physics is
removed or scaled. This was checked on mutated copies of the package: bend-back
removed, pressure centre or lift left on the rest footprint, leakage under immersed
fingers, bag force doubled, its cap or its moment dropped, ``rpm_ratio`` ignored, the
inlet density ratio ignored, the pressure rise taken from the atmosphere, the
from-cushion mass flow not taken from the cushion or taken at ambient density, the
table search stuck on its first segment, no extrapolation beyond the table: each
turns at least one test here red.

Tolerances: all expected values follow from the same arithmetic as the model's in a
possibly different order, so ``rel = 1e-12``; the excess pressure, a difference
``p_a (rho/rho_a)^kappa`` minus ``p_a``, loses ~20x in cancellation, still far inside. The orifice law is written out
with the model's documented regularisation ``dp / (dp^2 + delta^2)^(1/4)``, delta = 1 Pa
(``ses_sim.plenum.ORIFICE_DP_REGULARISATION_PA``), so it is exact too. Sums of mass flows
that nearly cancel are compared with an absolute tolerance of 1e-12 of the largest
term.
"""

from __future__ import annotations

import math

import pytest

from conftest import modified_ses35
from ses_sim.equilibrium import solve_equilibrium
from ses_sim.model import assemble, evaluate_at

REL = 1e-12
DELTA_PA = 1.0  # orifice regularisation scale, ses_sim.plenum.ORIFICE_DP_REGULARISATION_PA

LIFT_FAN = dict(name="lift fans", feeds="cushion", draws_from="atmosphere",
                q0_m3_s=150.0, p0_pa=4903.0, dq_dp_m3_s_pa=-0.0143)
BAG_FAN_ATM = dict(name="bag fan", feeds="bag", draws_from="atmosphere",
                   q0_m3_s=10.0, p0_pa=5600.0, dq_dp_m3_s_pa=-0.002)
# drawing from the cushion the bag fan only lifts the bag's ~700 Pa over the cushion
BAG_FAN_CUSHION = dict(name="bag fan", feeds="bag", draws_from="cushion",
                       q0_m3_s=10.0, p0_pa=700.0, dq_dp_m3_s_pa=-0.002)
# a lift-fan table of three segments of different slopes around the 4.9 kPa design point
LIFT_TABLE = dict(name="lift fans (table)", feeds="cushion", draws_from="atmosphere",
                  q_m3_s=[40.0, 120.0, 160.0, 200.0], p_pa=[7000.0, 5600.0, 4200.0, 1500.0])


# --- hand formulas ------------------------------------------------------------------
def _pressure(rho, env):
    """Excess pressure on the ambient adiabat."""
    return env.p_ambient_pa * (rho / env.rho_air_kg_m3) ** env.kappa - env.p_ambient_pa


def _density(p, env):
    return env.rho_air_kg_m3 * ((p + env.p_ambient_pa) / env.p_ambient_pa) ** (1.0 / env.kappa)


def _orifice(c_d, area, dp, rho_up):
    """``c_d A sign(dp) sqrt(2|dp|/rho)`` with the model's documented regularisation near dp = 0."""
    regularisation = (dp * dp / (dp * dp + DELTA_PA**2)) ** 0.25
    return c_d * area * math.copysign(math.sqrt(2.0 * abs(dp) / rho_up), dp) * regularisation


def _linear_fan(fan: dict, p):
    return fan["q0_m3_s"] + fan["dq_dp_m3_s_pa"] * (p - fan["p0_pa"])


def _table_fan(fan: dict, p):
    """Q(p) from a table with Q ascending and p descending: linear in p, end segments extended."""
    q, pp = fan["q_m3_s"], fan["p_pa"]
    k = 0
    while k < len(pp) - 2 and p < pp[k + 1]:  # segment k runs from pp[k] down to pp[k + 1]
        k += 1
    return q[k] + (q[k + 1] - q[k]) * (p - pp[k]) / (pp[k + 1] - pp[k])


def _fan_flow(fan: dict, pressure_rise, density_ratio=1.0):
    """Fan laws: at speed ratio n and inlet density ratio r, Q = n Q_rated(dp / (n^2 r))."""
    n = fan.get("rpm_ratio", 1.0)
    rated = _table_fan if "q_m3_s" in fan else _linear_fan
    return n * rated(fan, pressure_rise / (n * n * density_ratio))


class Craft:
    """An equilibrium of a ses35 variant and hand formulas for its air and seals."""

    def __init__(self, **sections):
        # vent valves held shut (their flows are not part of the budgets below)
        self.vessel = modified_ses35(ride_control={"enabled": False}, **sections)
        self.eq = solve_equilibrium(assemble(self.vessel))
        self.model = self.eq.model
        self.fans = sections.get("fans", [LIFT_FAN, BAG_FAN_ATM])
        self.i = {n: self.model.layout.state(n) for n in ("heave", "pitch", "heave_velocity", "pitch_rate",
                                                           "air_mass_cushion", "air_mass_bag")}

    def evaluate(self, y, waves=None):
        dy, o = evaluate_at(self.model, y, waves or {})
        return dy, (lambda name: self.model.output(o, name))

    def pose(self, y):
        """Heave and trim from the design waterline."""
        return (self.model.param("rigid_body.z3_eq") + y[self.i["heave"]],
                self.model.param("rigid_body.z5_eq") + y[self.i["pitch"]])

    def edge_above_water(self, y, x, edge_height, zeta):
        z3, z5 = self.pose(y)
        return edge_height + z3 - x * z5 - zeta

    def bow_edge_above_water(self, y, zeta=0.0):
        return self.edge_above_water(y, self.vessel.cushion.x_fwd_m, self.vessel.bow_seal.edge_height_m, zeta)

    def stern_edge_above_water(self, y, zeta=0.0):
        return self.edge_above_water(y, self.vessel.cushion.x_aft_m, self.vessel.stern_seal.edge_height_m, zeta)

    def cushion(self, y, zeta_bow=0.0):
        """Footprint, centroid, volume, density and pressure of the cushion by hand."""
        v = self.vessel
        c, bow, env = v.cushion, v.bow_seal, v.environment
        z3, z5 = self.pose(y)
        immersion = max(-self.bow_edge_above_water(y, zeta_bow), 0.0)
        x_fwd = c.x_fwd_m + immersion / math.tan(math.radians(bow.finger_angle_deg))
        area = c.beam_m * (x_fwd - c.x_aft_m)
        x_c = 0.5 * (x_fwd + c.x_aft_m)
        # the bent-back strip x_edge..x_fwd sees the water elevation at the edge
        wave_volume = c.beam_m * (x_fwd - c.x_fwd_m) * zeta_bow
        volume = (area * (c.wet_deck_height_m + self.model.param("cushion.depression") + z3 - x_c * z5)
                  - wave_volume - v.stern_seal.cushion_volume_taken_m3)
        rho = y[self.i["air_mass_cushion"]] / volume
        return dict(x_fwd=x_fwd, area=area, x_c=x_c, volume=volume, rho=rho, p=_pressure(rho, env))

    def bag(self, y):
        rho = y[self.i["air_mass_bag"]] / self.vessel.stern_seal.bag_volume_m3
        return dict(rho=rho, p=_pressure(rho, self.vessel.environment))

    def with_pressures(self, y, p_cushion=None, p_bag=None):
        """A copy of ``y`` with the air masses that give these excess pressures."""
        y = y.copy()
        env = self.vessel.environment
        if p_cushion is not None:
            y[self.i["air_mass_cushion"]] = _density(p_cushion, env) * self.cushion(y)["volume"]
        if p_bag is not None:
            y[self.i["air_mass_bag"]] = _density(p_bag, env) * self.vessel.stern_seal.bag_volume_m3
        return y

    def feed(self, y, zeta_bow=0.0):
        """Bag-to-cushion feed-hole mass flow [kg/s] by hand."""
        s = self.vessel.stern_seal
        cu, bag = self.cushion(y, zeta_bow), self.bag(y)
        dp = bag["p"] - cu["p"]
        rho_up = bag["rho"] if dp >= 0.0 else cu["rho"]
        return rho_up * _orifice(s.feed_hole_c_d, s.feed_hole_area_m2, dp, rho_up)

    def leak_bow(self, y, zeta_bow=0.0):
        cu = self.cushion(y, zeta_bow)
        gap = max(self.bow_edge_above_water(y, zeta_bow), 0.0)
        b = self.vessel.bow_seal
        return _orifice(b.c_d, self.vessel.cushion.beam_m * gap, cu["p"], cu["rho"])

    def leak_stern(self, y, zeta_bow=0.0, zeta_stern=0.0):
        cu = self.cushion(y, zeta_bow)
        gap = max(self.stern_edge_above_water(y, zeta_stern), 0.0)
        s = self.vessel.stern_seal
        return _orifice(s.c_d, self.vessel.cushion.beam_m * gap, cu["p"], cu["rho"])

    def fan_mass_flows(self, y, zeta_bow=0.0):
        """[(fan, Q, mdot, the plenum it draws from)] by hand."""
        env = self.vessel.environment
        cu, bag = self.cushion(y, zeta_bow), self.bag(y)
        plenum = {"cushion": cu, "bag": bag}
        out = []
        for fan in self.fans:
            to = plenum[fan["feeds"]]
            from_cushion = fan.get("draws_from", "atmosphere") == "cushion"
            p_from, rho_from = (cu["p"], cu["rho"]) if from_cushion else (0.0, env.rho_air_kg_m3)
            q = _fan_flow(fan, to["p"] - p_from, rho_from / env.rho_air_kg_m3)
            mdot = (rho_from if q >= 0.0 else to["rho"]) * q  # backflow carries the fed plenum's air
            out.append((fan, q, mdot, "cushion" if from_cushion else "atmosphere"))
        return out

    def air_mass_rates(self, y, zeta_bow=0.0, zeta_stern=0.0):
        """(d m_cushion/dt, d m_bag/dt, largest term) by hand: fans, feed holes, both seal gaps."""
        cu = self.cushion(y, zeta_bow)
        feed = self.feed(y, zeta_bow)
        leak = cu["rho"] * (self.leak_bow(y, zeta_bow) + self.leak_stern(y, zeta_bow, zeta_stern))
        dm_c, dm_b, terms = feed - leak, -feed, [feed, leak]
        for fan, _q, mdot, source in self.fan_mass_flows(y, zeta_bow):
            if fan["feeds"] == "cushion":
                dm_c += mdot
            else:
                dm_b += mdot
            if source == "cushion":
                dm_c -= mdot
            terms.append(mdot)
        return dm_c, dm_b, max(abs(t) for t in terms)


@pytest.fixture(scope="module")
def craft_fingers_30():
    # 30 deg fingers: cot = sqrt(3), so a dropped or inverted cotangent shows
    return Craft(bow_seal={"finger_angle_deg": 30.0})


@pytest.fixture(scope="module")
def craft_ses35():
    return Craft()


@pytest.fixture(scope="module")
def craft_table():
    return Craft(fans=[LIFT_TABLE, BAG_FAN_ATM])


@pytest.fixture(scope="module")
def craft_bag_from_cushion():
    return Craft(fans=[LIFT_FAN, BAG_FAN_CUSHION])


# --- 1. bow finger seal ---------------------------------------------------------------
@pytest.mark.parametrize("edge_above", [0.06, -0.05, -0.3], ids=["gap 6 cm", "immersed 5 cm", "immersed 30 cm"])
def test_bow_fingers_bend_back_moves_footprint_and_pressure_centre(craft_fingers_30, edge_above):
    craft = craft_fingers_30
    y = craft.eq.state()
    y[craft.i["heave"]], y[craft.i["pitch"]] = 0.02, 0.004  # off equilibrium, bow down
    zeta = craft.bow_edge_above_water(y) - edge_above  # wave at the bow that leaves the tips edge_above
    dy, out = craft.evaluate(y, {"wave_bow_seal": zeta})
    c = craft.vessel.cushion

    immersion = max(-edge_above, 0.0)
    x_fwd = c.x_fwd_m + immersion * math.sqrt(3.0)  # cot 30 deg
    area = c.beam_m * (x_fwd - c.x_aft_m)
    x_c = 0.5 * (x_fwd + c.x_aft_m)
    hand = craft.cushion(y, zeta)
    assert hand["x_fwd"] == pytest.approx(x_fwd, rel=REL)
    assert out("bow_immersion") == pytest.approx(immersion, rel=REL, abs=1e-15)
    assert out("gap_bow") == pytest.approx(max(edge_above, 0.0), rel=REL, abs=1e-15)
    assert out("cushion_area") == pytest.approx(area, rel=REL)
    assert out("cushion_x_centroid") == pytest.approx(x_c, rel=REL)
    assert out("v_cushion") == pytest.approx(hand["volume"], rel=REL)
    assert out("p_cushion") == pytest.approx(hand["p"], rel=REL)
    lift = hand["p"] * area
    assert out("f_cushion_heave") == pytest.approx(lift, rel=REL)
    assert out("f_cushion_pitch") == pytest.approx(-lift * x_c, rel=REL)
    if immersion > 0.0:
        # the pressure centre moved forward by half the bend-back: a bow-up moment
        assert x_c == pytest.approx(0.5 * immersion * math.sqrt(3.0), rel=REL)
        assert out("f_cushion_pitch") < -0.1 * lift * immersion
        assert out("q_leak_bow") == 0.0
    else:
        assert out("cushion_area") == c.beam_m * c.length_m
        q = _orifice(craft.vessel.bow_seal.c_d, c.beam_m * edge_above, hand["p"], hand["rho"])
        assert out("q_leak_bow") == pytest.approx(q, rel=REL)
    # the cushion's air budget has no bow leakage while the tips are immersed
    dm_c, dm_b, scale = craft.air_mass_rates(y, zeta_bow=zeta)
    assert dy[craft.i["air_mass_cushion"]] == pytest.approx(dm_c, abs=1e-12 * scale)
    assert dy[craft.i["air_mass_bag"]] == pytest.approx(dm_b, abs=1e-12 * scale)


def test_bow_fingers_bend_back_scales_with_cot_of_finger_angle(craft_fingers_30, craft_ses35):
    """The same immersion moves the forward end by i cot 30 = sqrt(3) i at 30 deg and by i at 45 deg."""
    immersion = 0.2
    ends = []
    for craft in (craft_fingers_30, craft_ses35):
        y = craft.eq.state()
        _, out = craft.evaluate(y, {"wave_bow_seal": craft.bow_edge_above_water(y) + immersion})
        ends.append((out("cushion_area") / craft.vessel.cushion.beam_m + craft.vessel.cushion.x_aft_m))
    x_edge = craft_ses35.vessel.cushion.x_fwd_m
    assert ends[0] - x_edge == pytest.approx(immersion * math.sqrt(3.0), rel=REL)
    assert ends[1] - x_edge == pytest.approx(immersion, rel=REL)


# --- 2. stern bag contact -------------------------------------------------------------
@pytest.mark.parametrize("immersion", [0.3, 1.0], ids=["contact 0.82 m", "contact capped at 2 m"])
def test_stern_bag_contact_force_and_moment(craft_ses35, immersion):
    craft = craft_ses35
    v = craft.vessel
    y = craft.eq.state()
    y[craft.i["heave"]], y[craft.i["pitch"]] = -0.01, -0.003
    y = craft.with_pressures(y, p_bag=6100.0)
    zeta = craft.stern_edge_above_water(y) + immersion
    dy_wet, out = craft.evaluate(y, {"wave_stern_seal": zeta})
    dy_dry, out_dry = craft.evaluate(y)

    s, x_edge, b = v.stern_seal, v.cushion.x_aft_m, v.cushion.beam_m
    contact = min(immersion / math.tan(math.radians(s.contact_slope_deg)), s.max_contact_length_m)
    assert (contact < s.max_contact_length_m) == (immersion == 0.3)
    p_bag = craft.bag(y)["p"]
    assert p_bag == pytest.approx(6100.0, rel=REL)
    force = p_bag * b * contact
    assert out("p_bag") == pytest.approx(p_bag, rel=REL)
    assert out("gap_stern") == 0.0
    assert out("q_leak_stern") == 0.0
    assert out("bag_contact_length") == pytest.approx(contact, rel=REL)
    assert out("f_seal_heave") == pytest.approx(force, rel=REL)
    assert out("f_seal_pitch") == pytest.approx(-force * x_edge, rel=REL)
    assert out("f_seal_pitch") == pytest.approx(-out("f_seal_heave") * x_edge, rel=REL)  # acts at the edge
    assert out("f_seal_heave") == pytest.approx(p_bag * b * out("bag_contact_length"), rel=REL)
    # dry, the same state has no contact; the wave at the stern changes nothing but the seal
    assert out_dry("bag_contact_length") == 0.0 and out_dry("f_seal_heave") == 0.0
    # the force reaches the hull: rigid-body accelerations change by M^-1 (F, -F x_edge)
    m = v.mass.mass_kg
    i_yy = m * (v.mass.kyy_m**2 + v.mass.zg_m**2)
    a3 = dy_wet[craft.i["heave_velocity"]] - dy_dry[craft.i["heave_velocity"]]
    a5 = dy_wet[craft.i["pitch_rate"]] - dy_dry[craft.i["pitch_rate"]]
    assert a3 == pytest.approx(out("f_seal_heave") / m, rel=REL)
    assert a5 == pytest.approx(out("f_seal_pitch") / i_yy, rel=REL)
    # and the cushion budget loses the stern leakage only
    dm_c, _, scale = craft.air_mass_rates(y, zeta_stern=zeta)
    assert dy_wet[craft.i["air_mass_cushion"]] == pytest.approx(dm_c, abs=1e-12 * scale)


# --- 3. tabulated fan -----------------------------------------------------------------
# pressures below the table, on its nodes, inside each segment, beyond stall, into backflow
TABLE_PRESSURES = [800.0, 1500.0, 3000.0, 4200.0, 4900.0, 5600.0, 6300.0, 7000.0, 7600.0, 8500.0]


@pytest.mark.parametrize("p_cushion", TABLE_PRESSURES)
def test_tabulated_fan_interpolates_and_extrapolates_linearly(craft_table, p_cushion):
    craft = craft_table
    env = craft.vessel.environment
    y = craft.with_pressures(craft.eq.state(), p_cushion=p_cushion)
    dy, out = craft.evaluate(y)
    p = craft.cushion(y)["p"]
    assert out("p_cushion") == pytest.approx(p, rel=REL)
    assert p == pytest.approx(p_cushion, rel=REL)
    # the table by hand, segment by segment (Q ascending, p descending)
    q_tab, p_tab = LIFT_TABLE["q_m3_s"], LIFT_TABLE["p_pa"]
    if p >= p_tab[1]:
        k = 0  # 5600..7000 Pa and beyond stall
    elif p >= p_tab[2]:
        k = 1
    else:
        k = 2  # 1500..4200 Pa and below the table
    q = q_tab[k] + (q_tab[k + 1] - q_tab[k]) / (p_tab[k + 1] - p_tab[k]) * (p - p_tab[k])
    if p_cushion in p_tab:
        assert q == pytest.approx(q_tab[p_tab.index(p_cushion)], rel=REL)
    assert out("q_fan_cushion") == pytest.approx(q, rel=REL)
    rho_in = env.rho_air_kg_m3 if q >= 0.0 else craft.cushion(y)["rho"]
    assert (q < 0.0) == (p_cushion == 8500.0)  # past 7700 Pa the extrapolated fan flows backwards
    assert out("mdot_fan_cushion") == pytest.approx(rho_in * q, rel=REL)
    dm_c, dm_b, scale = craft.air_mass_rates(y)
    assert dy[craft.i["air_mass_cushion"]] == pytest.approx(dm_c, abs=1e-12 * scale)


# --- 4. bag fan drawing from the cushion ------------------------------------------------
@pytest.mark.parametrize("p_cushion, p_bag", [(None, None), (6000.0, 6900.0), (3500.0, 3900.0), (5000.0, 12000.0)],
                         ids=["rest", "high cushion", "low cushion", "backflow"])
def test_bag_fan_from_cushion(craft_bag_from_cushion, p_cushion, p_bag):
    craft = craft_bag_from_cushion
    env = craft.vessel.environment
    y = craft.with_pressures(craft.eq.state(), p_cushion=p_cushion, p_bag=p_bag)
    dy, out = craft.evaluate(y)
    cu, bag = craft.cushion(y), craft.bag(y)
    assert out("p_cushion") == pytest.approx(cu["p"], rel=REL)
    assert out("p_bag") == pytest.approx(bag["p"], rel=REL)

    ratio = cu["rho"] / env.rho_air_kg_m3  # inlet density over the rated (ambient) one
    dp = bag["p"] - cu["p"]
    f = BAG_FAN_CUSHION
    q = f["q0_m3_s"] + f["dq_dp_m3_s_pa"] * (dp / ratio - f["p0_pa"])
    assert abs(q - _linear_fan(f, dp)) > 1e-3 * abs(q)  # the density ratio matters here
    assert out("q_fan_bag") == pytest.approx(q, rel=REL)
    mdot = (cu["rho"] if q >= 0.0 else bag["rho"]) * q
    assert (q < 0.0) == (p_bag == 12000.0)
    assert out("mdot_fan_bag") == pytest.approx(mdot, rel=REL)

    # the lift fan still draws from the atmosphere and sees p_c
    q_lift = _linear_fan(LIFT_FAN, cu["p"])
    assert out("q_fan_cushion") == pytest.approx(q_lift, rel=REL)
    # budgets: the bag fan's air leaves the cushion and enters the bag
    feed = craft.feed(y)
    leak = cu["rho"] * (craft.leak_bow(y) + craft.leak_stern(y))
    dm_c = env.rho_air_kg_m3 * q_lift + feed - leak - mdot
    dm_b = mdot - feed
    scale = max(abs(env.rho_air_kg_m3 * q_lift), abs(feed), abs(leak), abs(mdot))
    assert dy[craft.i["air_mass_cushion"]] == pytest.approx(dm_c, abs=1e-12 * scale)
    assert dy[craft.i["air_mass_bag"]] == pytest.approx(dm_b, abs=1e-12 * scale)
    if p_cushion is None:  # at rest the equilibrium (solved to ~1e-15) holds both plenums steady
        assert abs(dm_c) < 1e-12 * scale and abs(dm_b) < 1e-12 * scale


# --- 5. fan laws: rpm ratio -------------------------------------------------------------
RPM_CASES = {
    "linear fans": [dict(LIFT_FAN, rpm_ratio=1.08), dict(BAG_FAN_ATM, rpm_ratio=0.93)],
    "table fan and bag fan from cushion": [dict(LIFT_TABLE, rpm_ratio=0.9), dict(BAG_FAN_CUSHION, rpm_ratio=1.1)],
}


@pytest.fixture(scope="module", params=list(RPM_CASES))
def craft_rpm(request):
    return Craft(fans=RPM_CASES[request.param])


@pytest.mark.parametrize("p_cushion, p_bag", [(None, None), (3000.0, 3800.0), (6000.0, 6800.0)],
                         ids=["rest", "low pressures", "high pressures"])
def test_rpm_ratio_scales_flow_and_pressure_by_fan_laws(craft_rpm, p_cushion, p_bag):
    craft = craft_rpm
    env = craft.vessel.environment
    y = craft.with_pressures(craft.eq.state(), p_cushion=p_cushion, p_bag=p_bag)
    dy, out = craft.evaluate(y)
    cu, bag = craft.cushion(y), craft.bag(y)
    lift, bag_fan = craft.fans
    n_l, n_b = lift["rpm_ratio"], bag_fan["rpm_ratio"]
    rated_l = _table_fan if "q_m3_s" in lift else _linear_fan
    q_lift = n_l * rated_l(lift, cu["p"] / n_l**2)
    from_cushion = bag_fan["draws_from"] == "cushion"
    dp_bag = bag["p"] - cu["p"] if from_cushion else bag["p"]
    ratio = cu["rho"] / env.rho_air_kg_m3 if from_cushion else 1.0
    q_bag = n_b * _linear_fan(bag_fan, dp_bag / (n_b**2 * ratio))
    # n != 1 matters at these states
    assert abs(q_lift - rated_l(lift, cu["p"])) > 1e-2 * abs(q_lift)
    assert abs(q_bag - _linear_fan(bag_fan, dp_bag / ratio)) > 1e-2 * abs(q_bag)
    assert out("q_fan_cushion") == pytest.approx(q_lift, rel=REL)
    assert out("q_fan_bag") == pytest.approx(q_bag, rel=REL)
    assert out("mdot_fan_cushion") == pytest.approx(env.rho_air_kg_m3 * q_lift, rel=REL)
    rho_in_bag = cu["rho"] if from_cushion else env.rho_air_kg_m3
    assert out("mdot_fan_bag") == pytest.approx(rho_in_bag * q_bag, rel=REL)
    dm_c, dm_b, scale = craft.air_mass_rates(y)
    assert dy[craft.i["air_mass_cushion"]] == pytest.approx(dm_c, abs=1e-12 * scale)
    assert dy[craft.i["air_mass_bag"]] == pytest.approx(dm_b, abs=1e-12 * scale)
