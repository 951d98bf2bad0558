"""Cushion modes: Capytaine solve time and natural frequencies against the lid resolution.

The air-cushion supported barge of Pinkster et al. (1998) (``AcssBarge.pinkster_1998``)
solved by :func:`ses_sim.hydro.cushion_modes.solve_cushion_modes`: the walls and a lid at
the inner water level carrying generalized modes (a piston plus cosines), coupled with
heave, roll and pitch. The script measures

1. for the one-cushion barge, on lids from 0.19 m to 0.04 m panels (the walls' depth
   panels at half that, clustered to the bottoms): the panel and DOF counts, the wall
   time of a fresh Capytaine solve (no cache) over the same 17 frequencies 2-6 rad/s
   plus infinity, the peak RSS, and the heave, roll and pitch natural frequencies against
   the paper's Table I and against the finest mesh;
2. the same for the two-cushion barge up to 0.05 m;
3. the issue's reference case: 33 frequencies 1-9 rad/s on the 0.095 m lid, fresh and
   then from the BEM cache;
4. the natural frequencies against the number of modes: one solve with the complete
   cosine basis of the 0.095 m lid (as many modes as lid panels), truncated with
   ``select_modes`` (exact: every other DOF is held in each radiation problem);
5. the complete cosine basis against one DOF per lid panel on the 0.125 m lid (the same
   space of lid motions, so the same frequencies);
6. the rigid inner surface (``without_modes``), the air height 0.20 m instead of 0.18 m,
   rotations about the waterline instead of the centre of gravity, surge and sway free;
7. the solve time with one BLAS thread against the library's default threads.

Absolute times on this shared 2-core machine are noise (one run each); the ratios and
the frequencies are the result. Results are printed and written to
``benchmarks/results/bench_cushion_modes.{json,md}``.

Usage::

    PYTHONPATH=. python benchmarks/bench_cushion_modes.py           # about 5 minutes
    PYTHONPATH=. python benchmarks/bench_cushion_modes.py --quick   # lids down to 0.0625 m
"""

from __future__ import annotations

import argparse
import resource
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import machine_info, write_results  # noqa: E402

from ses_sim.hydro import cushion_modes as cm  # noqa: E402

TABLE_I = {1: {"Heave": 5.00, "Roll": 2.96, "Pitch": 4.33},
           2: {"Heave": 5.00, "Roll": 2.97, "Pitch": 4.97}}
DOFS = ("Heave", "Roll", "Pitch")
OMEGA = np.arange(2.0, 6.001, 0.25)          # 17 frequencies; 0.19 m panels resolve 6.36 rad/s
SIZES = {1: (0.19, 0.125, 0.095, 0.0625, 0.05, 0.04), 2: (0.19, 0.125, 0.095, 0.0625, 0.05)}
MODES = {1: (12, 2), 2: (6, 2)}              # highest cosine orders (per cushion), clipped to the lid


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def freqs(ds) -> dict[str, float]:
    nf = cm.natural_frequencies(ds, DOFS)
    return {d: float(nf.omega_n.sel(rigid_dof=d)) for d in DOFS}


def solve(n_cushions: int, size: float, omega=OMEGA, n_x=None, n_y=None, **kw):
    barge = cm.AcssBarge.pinkster_1998(n_cushions)
    bm = cm.barge_mesh(barge, size)
    nx, ny = bm.lid_grid[0]
    mx, my = MODES[n_cushions] if n_x is None else (n_x, n_y)
    t0 = time.perf_counter()
    ds = cm.solve_cushion_modes(barge, omega, size, n_x=min(mx, nx - 1), n_y=min(my, ny - 1), **kw)
    return ds, time.perf_counter() - t0


def lid_series(n_cushions: int, sizes) -> list[dict]:
    rows = []
    for size in sizes:
        ds, wall = solve(n_cushions, size)
        f = freqs(ds)
        rows.append(dict(panel_m=size, wall_panel_m=ds.attrs["wall_panel_size_m"],
                         wall_panels=ds.attrs["n_wall_panels"], lid_panels=ds.attrs["n_lid_panels"],
                         dofs=ds.attrs["n_dofs"], n_x=ds.attrs["n_x"], n_y=ds.attrs["n_y"],
                         frequencies=ds.sizes["omega"] + 1, solve_s=ds.attrs["solve_time_s"],
                         wall_s=wall, s_per_frequency=ds.attrs["solve_time_s"] / (ds.sizes["omega"] + 1),
                         peak_rss_mb=peak_rss_mb(), omega_n=f,
                         rigid_heave=freqs(cm.without_modes(ds))["Heave"]))
        r = rows[-1]
        print(f"  {n_cushions} cushion(s), {size} m: {r['wall_panels']}+{r['lid_panels']} panels, "
              f"{r['dofs']} DOFs, {r['solve_s']:.1f} s: " + ", ".join(f"{d} {v:.3f}" for d, v in f.items()),
              flush=True)
    finest = rows[-1]["omega_n"]
    for r in rows:
        r["vs_table_I"] = {d: r["omega_n"][d] / TABLE_I[n_cushions][d] - 1 for d in DOFS}
        r["vs_finest"] = {d: r["omega_n"][d] / finest[d] - 1 for d in DOFS}
    return rows


def mode_series() -> dict:
    barge = cm.AcssBarge.pinkster_1998(1)
    bm = cm.barge_mesh(barge, 0.095)
    nx, ny = bm.lid_grid[0]
    t0 = time.perf_counter()
    ds = cm.solve_cushion_modes(barge, OMEGA, 0.095, n_x=nx - 1, n_y=ny - 1)
    wall = time.perf_counter() - t0
    rows = []
    for mx, my in ((0, 0), (2, 0), (4, 0), (4, 2), (8, 2), (12, 2), (16, 4), (nx - 1, ny - 1)):
        sub = cm.select_modes(ds, mx, my)
        rows.append(dict(n_x=mx, n_y=my, dofs=sub.attrs["n_dofs"], omega_n=freqs(sub)))
        print(f"  modes up to x{mx} y{my} ({sub.attrs['n_dofs']} DOFs): "
              + ", ".join(f"{d} {v:.3f}" for d, v in rows[-1]["omega_n"].items()), flush=True)
    full = rows[-1]["omega_n"]
    for r in rows:
        r["vs_complete"] = {d: r["omega_n"][d] / full[d] - 1 for d in DOFS}
    return dict(panel_m=0.095, lid=[nx, ny], solve_s=ds.attrs["solve_time_s"], wall_s=wall,
                dofs=ds.attrs["n_dofs"], rows=rows)


def panels_vs_fourier() -> dict:
    barge = cm.AcssBarge.pinkster_1998(1)
    nx, ny = cm.barge_mesh(barge, 0.125).lid_grid[0]
    out = {}
    for basis in ("fourier", "panels"):
        t0 = time.perf_counter()
        ds = cm.solve_cushion_modes(barge, OMEGA, 0.125, basis=basis, n_x=nx - 1, n_y=ny - 1)
        out[basis] = dict(dofs=ds.attrs["n_dofs"], solve_s=ds.attrs["solve_time_s"],
                          wall_s=time.perf_counter() - t0, omega_n=freqs(ds))
    out["max_relative_difference"] = max(abs(out["panels"]["omega_n"][d] / out["fourier"]["omega_n"][d] - 1)
                                         for d in DOFS)
    print(f"  complete cosines against panel DOFs: max difference {out['max_relative_difference']:.1e}", flush=True)
    return out


def sensitivities() -> dict:
    base, _ = solve(1, 0.095, cache=CACHE)
    out = {"base": freqs(base)}
    variants = {
        "air height 0.20 m": dict(barge=cm.AcssBarge.pinkster_1998(1, air_height_m=0.20)),
        "rotations about the waterline": dict(rotation_center_z_m=0.0),
        "surge and sway free": dict(rigid_dofs=cm.ALL_RIGID_DOFS),
    }
    for label, kw in variants.items():
        barge = kw.pop("barge", cm.AcssBarge.pinkster_1998(1))
        ds = cm.solve_cushion_modes(barge, OMEGA, 0.095, n_x=12, n_y=2, cache=CACHE, **kw)
        out[label] = freqs(ds)
        print(f"  {label}: " + ", ".join(f"{d} {v:.3f}" for d, v in out[label].items()), flush=True)
    two, _ = solve(2, 0.095, cache=CACHE)
    out["two cushions, air height 0.20 m"] = freqs(cm.solve_cushion_modes(
        cm.AcssBarge.pinkster_1998(2, air_height_m=0.20), OMEGA, 0.095, n_x=6, n_y=2, cache=CACHE))
    out["two cushions"] = freqs(two)
    out["rigid inner surface"] = freqs(cm.without_modes(base))
    return out


def threads() -> dict:
    omega = np.arange(3.0, 4.01, 0.25)
    out = {}
    for label, n in (("one BLAS thread", 1), ("default threads", None)):
        ds, _ = solve(1, 0.095, omega=omega, n_threads=n)
        out[label] = ds.attrs["solve_time_s"] / (len(omega) + 1)
    print(f"  s per frequency: {out}", flush=True)
    return out


def pct(x: float) -> str:
    return f"{100 * x:+.1f}%"


def report(res: dict) -> str:
    m = res["machine"]
    lines = [
        "# Cushion modes: Capytaine solve time against the lid resolution",
        "",
        "The air-cushion supported barge of Pinkster et al. (1998), free floating, one and two cushions "
        "(`ses_sim.hydro.cushion_modes`): walls + a lid at the inner water level with a piston and cosine "
        "modes, coupled with heave, roll and pitch about the centre of gravity. Fresh solves (no BEM cache), "
        f"one BLAS thread. Machine: {m['cpus']} CPUs shared with other jobs; Python {m['python']}, numpy "
        f"{m['numpy']}, capytaine {res['capytaine']}; commit {m['git_commit'][:10]}"
        f"{' (tree modified)' if m['git_dirty'] else ''}. One run each: absolute times are noise, the "
        f"ratios and the frequencies are the result. Whole benchmark: {res['total_wall_s']:.0f} s"
        f"{' (--quick)' if res['quick'] else ''}.",
        "",
    ]
    for nc in (1, 2):
        rows = res["lid_series"][str(nc)]
        t = TABLE_I[nc]
        lines += [
            f"## {'One cushion' if nc == 1 else 'Two cushions'}: against the lid resolution",
            "",
            f"{len(OMEGA)} frequencies {OMEGA[0]:g}-{OMEGA[-1]:g} rad/s plus infinity; cosine orders up to "
            f"x{MODES[nc][0]} y{MODES[nc][1]}{' per cushion' if nc == 2 else ''}; depth panels on the walls at "
            f"half the lid's, clustered to the bottoms. Table I: heave {t['Heave']:.2f}, roll {t['Roll']:.2f}, "
            f"pitch {t['Pitch']:.2f} rad/s. Peak RSS: of the benchmark process so far (it only grows).",
            "",
            "| lid panel [m] | panels (walls + lid) | DOFs | solve [s] | s/freq | peak RSS [MB] | heave | roll | pitch "
            "| vs Table I (h / r / p) | vs finest (h / r / p) | rigid-surface heave |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for r in rows:
            f = r["omega_n"]
            lines.append(
                f"| {r['panel_m']} | {r['wall_panels'] + r['lid_panels']} ({r['wall_panels']} + {r['lid_panels']}) "
                f"| {r['dofs']} | {r['solve_s']:.1f} | {r['s_per_frequency']:.2f} | {r['peak_rss_mb']:.0f} "
                f"| {f['Heave']:.3f} | {f['Roll']:.3f} | {f['Pitch']:.3f} "
                f"| {' / '.join(pct(r['vs_table_I'][d]) for d in DOFS)} "
                f"| {' / '.join(pct(r['vs_finest'][d]) for d in DOFS)} | {r['rigid_heave']:.1f} |")
        lines.append("")
    ref = res["issue_case"]
    lines += [
        "## The issue's reference case",
        "",
        f"0.095 m lid ({ref['panels']} panels, {ref['lid_panels']} on the lid), {ref['dofs']} DOFs, "
        f"{ref['frequencies']} frequencies 1-9 rad/s plus infinity: fresh solve {ref['solve_s']:.1f} s, "
        f"again from the BEM cache {ref['cached_s']:.2f} s. Natural frequencies: "
        + ", ".join(f"{d} {v:.3f} rad/s ({pct(v / TABLE_I[1][d] - 1)})" for d, v in ref["omega_n"].items()) + ".",
        "",
        "## Against the number of modes",
        "",
    ]
    ms = res["mode_series"]
    lines += [
        f"One solve on the 0.095 m lid ({ms['lid'][0]} x {ms['lid'][1]} panels) with the complete cosine basis "
        f"({ms['dofs']} DOFs, {ms['solve_s']:.1f} s), truncated with `select_modes`:",
        "",
        "| cosine orders | DOFs | heave | roll | pitch | vs complete basis (h / r / p) |",
        "|---|---|---|---|---|---|",
    ]
    for r in ms["rows"]:
        f = r["omega_n"]
        label = "piston only" if r["n_x"] == r["n_y"] == 0 else f"x ≤ {r['n_x']}, y ≤ {r['n_y']}"
        lines.append(f"| {label} | {r['dofs']} | {f['Heave']:.3f} | {f['Roll']:.3f} | {f['Pitch']:.3f} "
                     f"| {' / '.join(pct(r['vs_complete'][d]) for d in DOFS)} |")
    pf = res["panels_vs_fourier"]
    lines += [
        "",
        f"Complete cosine basis against one DOF per lid panel on the 0.125 m lid ({pf['panels']['dofs']} DOFs "
        f"each): largest difference in the natural frequencies {pf['max_relative_difference']:.1e}; solve "
        f"{pf['fourier']['solve_s']:.1f} s and {pf['panels']['solve_s']:.1f} s.",
        "",
        "## Sensitivities (0.095 m lid)",
        "",
        "| case | heave | roll | pitch |",
        "|---|---|---|---|",
    ]
    for label, f in res["sensitivities"].items():
        lines.append(f"| {label} | {f['Heave']:.4f} | {f['Roll']:.4f} | {f['Pitch']:.4f} |")
    th = res["threads"]
    lines += [
        "",
        "The rigid inner surface (modes dropped) is the closed air spring over flat water: its heave "
        "frequency is set by κ(p_a + p_c)A_c²/V_c against the barge's mass and the walls' small added mass. "
        "The air spring is about a hundred times stiffer than the inner water's ρgA_c, so the air height "
        "(0.18 m as the paper states, or 0.20 m from its deck and water levels) hardly matters. "
        "With surge and sway free, roll couples with sway (the walls' sway added mass acts below the CG); "
        "Table I's roll frequency matches roll about the CG with sway held.",
        "",
        f"BLAS threads (0.095 m lid, 5 frequencies): {th['one BLAS thread']:.2f} s per frequency with one thread, "
        f"{th['default threads']:.2f} s with the default ({th['default threads'] / th['one BLAS thread']:.1f}x).",
        "",
    ]
    return "\n".join(lines)


CACHE = None


def main() -> None:
    global CACHE
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="lids down to 0.0625 m only")
    args = ap.parse_args()
    t_start = time.perf_counter()
    res = {"machine": machine_info(untracked=False), "quick": args.quick}
    import capytaine
    res["capytaine"] = capytaine.__version__
    with tempfile.TemporaryDirectory(prefix="bench-cushion-") as tmp:
        CACHE = Path(tmp)
        res["lid_series"] = {}
        for nc in (1, 2):
            print(f"lid series, {nc} cushion(s)", flush=True)
            sizes = [s for s in SIZES[nc] if not args.quick or s >= 0.0625]
            res["lid_series"][str(nc)] = lid_series(nc, sizes)
        print("the issue's case", flush=True)
        omega33 = np.linspace(1.0, 9.0, 33)
        ds, _ = solve(1, 0.095, omega=omega33, cache=CACHE)
        t0 = time.perf_counter()
        again, _ = solve(1, 0.095, omega=omega33, cache=CACHE)
        cached = time.perf_counter() - t0
        assert again.attrs["cache_hit"] == 1
        res["issue_case"] = dict(panels=ds.attrs["n_wall_panels"] + ds.attrs["n_lid_panels"],
                                 lid_panels=ds.attrs["n_lid_panels"], dofs=ds.attrs["n_dofs"],
                                 frequencies=len(omega33), solve_s=ds.attrs["solve_time_s"], cached_s=cached,
                                 omega_n=freqs(ds))
        print(f"  {res['issue_case']}", flush=True)
        print("modes", flush=True)
        res["mode_series"] = mode_series()
        res["panels_vs_fourier"] = panels_vs_fourier()
        print("sensitivities", flush=True)
        res["sensitivities"] = sensitivities()
        print("threads", flush=True)
        res["threads"] = threads()
    res["total_wall_s"] = time.perf_counter() - t_start
    text = report(res)
    print(text)
    write_results("bench_cushion_modes", res, text)


if __name__ == "__main__":
    main()
