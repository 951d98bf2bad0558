"""What a study found: sensitivity indices with confidence intervals (SALib), plots, a Markdown report."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .study import Study, design_matrix


def indices(study: Study, table) -> dict[str, dict]:
    """Per numeric output, the design's sensitivity measures.

    - ``sobol``: first-order S1 and total ST with their confidence half-widths;
    - ``morris``: μ, μ*, σ and the μ* confidence half-width;
    - ``ff``: main effects;
    - ``oat``: each parameter's output at its lowest and highest level, against the base case;
    - ``grid``: response curves, the output against the first parameter for each
      combination of the others' levels.

    Indices need every case of the design: an output with failed cases gets
    ``{"failed": n}`` instead (the cases are in the table with their messages).
    """
    from SALib.analyze import ff, morris, sobol

    d = study.design
    problem = study.problem()
    x = design_matrix(study)
    out = {}
    by_index = table.set_index("index") if len(table) else table
    for o in study.outputs:
        if o.statistic == "status":
            continue
        y = np.array([float(by_index[o.name].get(i, math.nan)) if len(table) else math.nan for i in range(len(x))])
        bad = int(np.sum(~np.isfinite(y)))
        if bad:
            out[o.name] = {"failed": bad}
            continue
        if d.method == "sobol":
            r = sobol.analyze(problem, y, calc_second_order=d.second_order, conf_level=d.confidence, seed=d.seed)
            out[o.name] = {k: np.asarray(r[k]).tolist() for k in ("S1", "S1_conf", "ST", "ST_conf")}
        elif d.method == "morris":
            r = morris.analyze(problem, x, y, conf_level=d.confidence, num_levels=d.levels, seed=d.seed)
            out[o.name] = {k: np.asarray(r[k]).tolist() for k in ("mu", "mu_star", "sigma", "mu_star_conf")}
        elif d.method == "ff":
            r = ff.analyze(study.problem(), x, y, seed=d.seed)  # SALib adds the dummies to the dict it gets
            effects = np.asarray(r["ME"])
            k = len(study.parameters)
            # SALib pads the design with dummy factors to a power of two: their effects
            # show the noise level the real ones are judged against
            out[o.name] = {"ME": effects[:k].tolist(), "dummy_ME": effects[k:].tolist()}
        elif d.method == "oat":
            base = y[0]
            lo, hi = [], []
            for j in range(len(problem["names"])):
                varied = [i for i in range(1, len(x)) if x[i, j] != x[0, j]]
                vals = [(x[i, j], y[i]) for i in varied] + [(x[0, j], base)]
                vals.sort()
                lo.append(vals[0][1])
                hi.append(vals[-1][1])
            out[o.name] = {"base": float(base), "at_low": lo, "at_high": hi}
        else:
            # response curves: the output against the first parameter, one curve per
            # combination of the others' levels (an RAO curve per configuration)
            curves = []
            others = [tuple(row) for row in x[:, 1:]]
            for combo in dict.fromkeys(others):
                rows = [i for i, o_ in enumerate(others) if o_ == combo]
                rows.sort(key=lambda i: x[i, 0])
                curves.append({"at": dict(zip(problem["names"][1:], combo)), "levels": x[rows, 0].tolist(),
                               "values": y[rows].tolist()})
            out[o.name] = {"curves": curves}
    return out


def plot_indices(study: Study, result: dict, path: str | Path) -> Path | None:
    """The design's figure: a tornado (OAT), μ*–σ (Morris), S1/ST bars (Sobol'), main effects, or curves."""
    outputs = [o for o in study.outputs if o.statistic != "status" and "failed" not in result.get(o.name, {"failed": 1})]
    if not outputs:
        return None
    names = study.problem()["names"]
    fig = Figure(figsize=(10, 3.2 * len(outputs) + 0.5), constrained_layout=True)
    FigureCanvasAgg(fig)
    axes = np.atleast_1d(fig.subplots(len(outputs), 1))
    method = study.design.method
    for ax, o in zip(axes, outputs):
        r = result[o.name]
        y = np.arange(len(names))
        if method == "sobol":
            ax.barh(y - 0.2, r["S1"], 0.4, xerr=r["S1_conf"], label="first order S1")
            ax.barh(y + 0.2, r["ST"], 0.4, xerr=r["ST_conf"], label="total order ST")
            ax.set_yticks(y, names)
            ax.set_xlabel("Sobol' index")
            ax.legend(fontsize=8)
        elif method == "morris":
            ax.errorbar(r["mu_star"], r["sigma"], xerr=r["mu_star_conf"], fmt="o")
            for k, n in enumerate(names):
                ax.annotate(n, (r["mu_star"][k], r["sigma"][k]), fontsize=8)
            ax.set_xlabel("μ* (mean absolute elementary effect)")
            ax.set_ylabel("σ")
        elif method == "oat":
            lo = np.array(r["at_low"]) - r["base"]
            hi = np.array(r["at_high"]) - r["base"]
            order = np.argsort(np.maximum(np.abs(lo), np.abs(hi)))
            ax.barh(y, lo[order], label="lowest level")
            ax.barh(y, hi[order], label="highest level", alpha=0.7)
            ax.set_yticks(y, [names[k] for k in order])
            ax.axvline(0.0, color="k", lw=0.8)
            ax.set_xlabel(f"change of {o.name} from the base case ({r['base']:.4g})")
            ax.legend(fontsize=8)
        elif method == "ff":
            ax.barh(y, r["ME"])
            ax.set_yticks(y, names)
            ax.set_xlabel("main effect")
        else:
            for c in r["curves"]:
                label = ", ".join(f"{k} = {v:g}" for k, v in c["at"].items()) or o.name
                ax.plot(c["levels"], c["values"], "o-", label=label)
            ax.set_xlabel(names[0])
            ax.set_ylabel(o.name)
            ax.legend(fontsize=7)
        ax.set_title(f"{o.name}: {o.statistic} of {o.channel}", fontsize=10)
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"study {study.name} ({method})")
    path = Path(path)
    fig.savefig(path, dpi=100)
    return path


def markdown_report(study: Study, table, result: dict, figure: Path | None) -> str:
    """The study's summary: cases by status, the indices with their confidence intervals, the figure."""
    names = study.problem()["names"]
    status = table["status"].value_counts().to_dict() if len(table) else {}
    lines = [f"# Study {study.name}", "", study.description, "",
             f"Design: {study.design.method}, {len(design_matrix(study))} cases; stored: {len(table)} "
             f"({', '.join(f'{n} {k}' for k, n in status.items())}). Vessel {study.vessel}, sea {study.sea.kind}, "
             f"{study.run.duration_s:g} s runs.", ""]
    level = f"{study.design.confidence:.0%}"
    for o in study.outputs:
        if o.statistic == "status":
            continue
        r = result.get(o.name, {})
        lines += [f"## {o.name} ({o.statistic} of {o.channel})", ""]
        if "failed" in r:
            lines += [f"{r['failed']} cases have no value (failed or stopped): no indices; see the table.", ""]
            continue
        if study.design.method == "sobol":
            lines += [f"| parameter | S1 | ± ({level}) | ST | ± ({level}) |", "|---|---|---|---|---|"]
            lines += [f"| {n} | {r['S1'][k]:.3f} | {r['S1_conf'][k]:.3f} | {r['ST'][k]:.3f} | {r['ST_conf'][k]:.3f} |"
                      for k, n in enumerate(names)]
        elif study.design.method == "morris":
            lines += [f"| parameter | μ | μ* | ± μ* ({level}) | σ |", "|---|---|---|---|---|"]
            lines += [f"| {n} | {r['mu'][k]:.4g} | {r['mu_star'][k]:.4g} | {r['mu_star_conf'][k]:.4g} | "
                      f"{r['sigma'][k]:.4g} |" for k, n in enumerate(names)]
        elif study.design.method == "ff":
            lines += ["| parameter | main effect |", "|---|---|"]
            lines += [f"| {n} | {r['ME'][k]:.4g} |" for k, n in enumerate(names)]
            if r["dummy_ME"]:
                lines += ["", "Dummy factors (the design's padding; their effects are the noise level): "
                          + ", ".join(f"{v:.3g}" for v in r["dummy_ME"]) + "."]
        elif study.design.method == "oat":
            lines += [f"Base case: {r['base']:.4g}.", "", "| parameter | at its lowest level | at its highest |",
                      "|---|---|---|"]
            lines += [f"| {n} | {r['at_low'][k]:.4g} | {r['at_high'][k]:.4g} |" for k, n in enumerate(names)]
        else:
            lines += [f"| {', '.join(names[1:]) or '-'} | " + " | ".join(f"{names[0]} = {v:g}" for v in
                                                                      r["curves"][0]["levels"]) + " |",
                      "|---|" + "---|" * len(r["curves"][0]["levels"])]
            for c in r["curves"]:
                at = ", ".join(f"{v:g}" for v in c["at"].values()) or "-"
                lines.append(f"| {at} | " + " | ".join(f"{v:.4g}" for v in c["values"]) + " |")
        lines.append("")
    failed = table[table["status"] != "completed"] if len(table) else table
    if len(failed):
        lines += ["## Cases that did not complete", "", "| case | status | message |", "|---|---|---|"]
        lines += [f"| {int(r['index'])} | {r['status']} | {r['message']} |" for _, r in failed.head(50).iterrows()]
        lines.append("")
    if figure is not None:
        lines += [f"![indices]({figure.name})", ""]
    return "\n".join(lines)
