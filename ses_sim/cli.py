"""The ``ses-sim`` command line.

Bad input exits with status 2 and a one-line message naming the field and the fix;
no traceback.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

DESCRIPTION = """\
Nonlinear time-domain simulation of surface effect ships in head seas.

Examples:
  ses-sim run                                 ses35 in the default JONSWAP sea, writes ses35.mcap
  ses-sim run ses35 --sea regular --height 0.5 --period 4
  ses-sim run my_craft.toml --sea calm --initial-heave 0.05 --duration 20
  ses-sim vessels                             list the built-in vessels
  ses-sim show ses35                          print the config and its static equilibrium
  ses-sim replay ses35.mcap                   replay a run in the Rerun viewer (--save out.rrd headless)
  ses-sim rao ses35 --steepness 0.01 0.05     RAOs from regular-wave runs and the linear model (--linear: it alone)
  ses-sim stats ses35.mcap                    spectra, significant values and ISO 2631 ride quality of a run
  ses-sim sweep demo                          a sensitivity study (--list: the built-in ones; --resume continues)
  ses-sim hydro build my_craft.toml           run the BEM (Capytaine) for the side hulls
  ses-sim hydro inspect my_craft.hydro.nc     kernel quality report and a figure of A, B, K, the fit
"""


class _Formatter(argparse.ArgumentDefaultsHelpFormatter):
    """Shows an option's default, unless its help already says it or there is none to show."""

    def _get_help_string(self, action):
        text = action.help or ""
        if "default" in text or action.default in (None, [], False, argparse.SUPPRESS):
            return text
        return super()._get_help_string(action)


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, like every other error of the CLI."""

    def error(self, message: str):
        where = self.prog.removeprefix("ses-sim").strip()
        self.exit(2, f"ses-sim: error: {where + ': ' if where else ''}{message} (see `{self.prog} --help`)\n")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="ses-sim", description=DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter)
    # -v and --debug work before and after the command; given after, the subparser's
    # copy (SUPPRESS: no default of its own) sets them
    common = _Parser(add_help=False)
    for parser, default in ((p, False), (common, argparse.SUPPRESS)):
        parser.add_argument("-v", "--verbose", action="store_true", default=default,
                            help="report progress details (library log messages at INFO)")
        parser.add_argument("--debug", action="store_true", default=default,
                            help="show everything, and the traceback of an error")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    # the overrides of the craft that run and rao share (_overridden applies them)
    craft = _Parser(add_help=False)
    craft.add_argument("--speed-kn", type=float, default=None, help="forward speed [kn] (default: the vessel's)")
    craft.add_argument("--ride-control", choices=["on", "off"], default=None,
                       help="ride-control vent valves on, or off (held shut); default: as the vessel file says")
    craft.add_argument("--restoring", choices=["linear", "nonlinear"], default=None,
                       help="hull buoyancy linearised about the equilibrium, or over the instantaneous wetted hull "
                            "under the wave (hull.restoring); default: as the vessel file says")
    craft.add_argument("--keel-emergence", choices=["stop", "report"], default=None,
                       help="with the linear restoring, a keel out of the water stops the run (stop), or is counted "
                            "in the summary (report) (hull.keel_emergence); default: as the vessel file says")
    craft.add_argument("--water-response", choices=["incident", "strip2d", "patch3d"], default=None,
                       help="the water under the cushion: the incident wave over the static depression, or also "
                            "its response to the cushion pressure's oscillations, as a 2-D strip (deep side walls) "
                            "or a 3-D free patch (no walls) (cushion.water_response); default: as the vessel file "
                            "says")
    craft.add_argument("--seal-water", choices=["incident", "cushion_waves"], default=None,
                       help="the water the seal gaps and the wet deck see at the cushion's ends: the incident wave, "
                            "or also the cushion-generated waves' end elevations (needs --water-response strip2d) "
                            "(cushion.seal_water); default: as the vessel file says")

    r = sub.add_parser("run", parents=[common, craft], help="simulate a vessel in a head sea and write an MCAP log",
                       formatter_class=_Formatter,
                       description="Simulate heave, pitch, cushion and bag pressure of a vessel in head seas. "
                       "Motions are measured from the static equilibrium; pitch is positive bow down.")
    r.add_argument("vessel", nargs="?", default="ses35", help="built-in vessel name or path to a vessel .toml")
    r.add_argument("--from", dest="from_log", type=Path, default=None, metavar="RUN.mcap",
                   help="run the exact case a log records (its vessel, sea and options); other options are ignored "
                   "except --out, --rerun and --quiet")
    r.add_argument("--sea", choices=["calm", "regular", "jonswap", "pm"], default=None,
                   help="sea state: calm water, a regular wave, or an irregular JONSWAP / Pierson-Moskowitz sea "
                   "(default: jonswap for a ship, calm for an air-cushion supported structure)")
    r.add_argument("--height", type=float, default=0.5, help="regular wave height, crest to trough [m]")
    r.add_argument("--period", type=float, default=4.0, help="regular wave period [s]")
    r.add_argument("--hs", type=float, default=0.5, help="significant wave height of the irregular sea [m]")
    r.add_argument("--tp", type=float, default=6.0, help="peak period of the irregular sea [s]")
    r.add_argument("--gamma", type=float, default=3.3, help="JONSWAP peak enhancement factor")
    r.add_argument("--seed", type=int, default=1, help="random seed of the irregular sea (same seed, same record)")
    r.add_argument("--accept-spectrum-cut", action="store_true",
                   help="run an irregular sea even when the frequency cut keeps less than 95 %% of its energy")
    r.add_argument("--duration", type=float, default=300.0, help="simulated time [s]")
    r.add_argument("--dt", type=float, default=0.005, help="Runge-Kutta time step [s]")
    r.add_argument("--log-rate", type=float, default=100.0, help="logged samples per second [Hz]")
    r.add_argument("--ramp", type=float, default=10.0, help="wave start-up ramp [s]")
    r.add_argument("--out", type=Path, default=None, help="MCAP log file (default: VESSEL.mcap)")
    r.add_argument("--initial-heave", type=float, default=0.0, help="free-decay start: heave offset [m], up positive")
    r.add_argument("--initial-pitch", type=float, default=0.0, help="free-decay start: pitch offset [deg], bow down positive")
    r.add_argument("--no-memory", action="store_true", help="switch off the radiation memory")
    r.add_argument("--rerun", nargs="?", const="auto", choices=["auto", "spawn", "save"], default=None,
                   help="send the run to a Rerun viewer as it goes (spawn), or save a .rrd beside the MCAP "
                   "(save); without a value: spawn where there is a display, else save")
    r.add_argument("--quiet", action="store_true", help="no progress bar")

    rp = sub.add_parser("replay", parents=[common], help="replay a run's MCAP log in the Rerun viewer",
                        description="Build a Rerun recording from an MCAP log (3-D hull over the waves, "
                        "seals and gaps, every channel plotted by subsystem) and show, save or serve it.")
    rp.add_argument("log", type=Path, help="MCAP log of a run")
    mode = rp.add_mutually_exclusive_group()
    mode.add_argument("--spawn", action="store_true", help="open the Rerun viewer (default where there is a display)")
    mode.add_argument("--save", type=Path, metavar="OUT.rrd", help="write a .rrd file (headless)")
    mode.add_argument("--serve", action="store_true", help="serve the recording to viewers (gRPC and web)")

    ra = sub.add_parser("rao", parents=[common, craft], help="RAOs in regular head waves: time-domain runs and the linear model",
                        formatter_class=_Formatter,
                        description="Run regular head waves over encounter frequencies and steepnesses kA, "
                        "fit every channel's first harmonic over whole settled periods, and compare with the "
                        "linear frequency-domain model of the same craft. Writes OUT.nc (the time-domain set, and "
                        "the linear model in its group 'linear'), OUT.csv and OUT.png; with --linear, "
                        "OUT_linear.nc, .csv and .png.")
    ra.add_argument("vessel", nargs="?", default="ses35", help="built-in vessel name or path to a vessel .toml")
    ra.add_argument("--omega-e", type=float, nargs=2, default=None, metavar=("MIN", "MAX"),
                    help="encounter-frequency range [rad/s] (default: 0.3 rad/s to 1.5 x the cushion resonance, as far as "
                    "the hydro data's wave frequencies reach; above the data the linear model continues the hull "
                    "coefficients with their assumed tails)")
    ra.add_argument("--n-omega", type=int, default=30, help="number of frequencies")
    ra.add_argument("--steepness", type=float, nargs="+", default=None, metavar="KA",
                    help="wave steepnesses kA of the time-domain runs (default: 0.01 0.03 0.05 for a ship, "
                         "0.001 0.002 0.004 for a barge)")
    ra.add_argument("--linear", action="store_true", help="the linear model only (no time-domain runs)")
    ra.add_argument("--settle", type=float, default=60.0, help="simulated time each run settles before the analysis [s]")
    ra.add_argument("--window-periods", type=int, default=10, help="encounter periods in each analysis window")
    ra.add_argument("--dt", type=float, default=0.005, help="Runge-Kutta time step [s]")
    ra.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    ra.add_argument("--out", type=Path, default=None, metavar="PREFIX", help="output prefix (default: VESSEL_rao)")
    ra.add_argument("--quiet", action="store_true", help="no progress bar")

    st = sub.add_parser("stats", parents=[common], help="irregular-sea statistics of a run log: spectra, levels, ISO 2631",
                        formatter_class=_Formatter,
                        description="Welch spectra with their confidence band against the linear model's |RAO|² S, "
                        "RMS and significant values, maxima and zero-crossing periods, and ISO 2631-1 weighted "
                        "accelerations (W_k RMS and VDV, W_f motion sickness dose value) at the bow, CG, stern "
                        "and any --station.")
    st.add_argument("log", type=Path, help="MCAP log of a run")
    st.add_argument("--after", type=float, default=None,
                    help="start of the analysed record [s] (default: the run's ramp + 30 s)")
    st.add_argument("--station", action="append", default=[], metavar="NAME=X",
                    help="also the vertical acceleration at body station x [m], forward positive (repeatable)")
    st.add_argument("--segment", type=float, default=None, help="Welch segment [s] (default: record/8, at most 200 s)")
    st.add_argument("--no-linear", action="store_true", help="no linear prediction")
    st.add_argument("--png", type=Path, default=None, help="figure of the spectra (default: LOG_stats.png in the working folder)")
    st.add_argument("--nc", type=Path, default=None, help="also write the statistics as NetCDF")

    sw = sub.add_parser("sweep", parents=[common], help="parameter sensitivity study: cases in parallel, a resumable store, indices",
                        formatter_class=_Formatter,
                        description="Run a study file's cases (one-at-a-time, grid, fractional factorial, Morris or "
                        "Sobol' through SALib) on all cores or a dask cluster, store one Parquet row per case as it "
                        "finishes, and write the sensitivity indices with a report and a figure.")
    sw.add_argument("study", nargs="?", default=None, help="a study .toml, or the name of a built-in study")
    sw.add_argument("--list", action="store_true", help="list the built-in studies")
    sw.add_argument("--store", type=Path, default=None, help="results folder (default: STUDY_study in the working folder)")
    sw.add_argument("--resume", action="store_true", help="continue a store: run only the cases it has no row for")
    sw.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    sw.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help="run on a dask.distributed scheduler at ADDRESS, or 'local' for a LocalCluster")
    sw.add_argument("--quiet", action="store_true", help="no progress bar")

    sub.add_parser("vessels", parents=[common], help="list the built-in vessels")
    s = sub.add_parser("show", parents=[common], help="print a vessel's config and its solved static equilibrium")
    s.add_argument("vessel", help="built-in vessel name or path to a vessel .toml")

    h = sub.add_parser("hydro", parents=[common], help="side-hull hydrodynamics (BEM)")
    hsub = h.add_subparsers(dest="hydro_command", metavar="HYDRO_COMMAND")
    b = hsub.add_parser("build", parents=[common], help="run Capytaine for the vessel's side hulls at its equilibrium draft")
    b.add_argument("vessel", help="built-in vessel name or path to a vessel .toml")
    b.add_argument("--out", type=Path, default=None, help="output NetCDF (default: the vessel's hydro.file)")
    i = hsub.add_parser("inspect", parents=[common], help="kernel quality report and a figure of a hydro file",
                        formatter_class=_Formatter)
    i.add_argument("file", type=Path, help="hydro NetCDF file")
    i.add_argument("--speed-kn", type=float, default=0.0, help="forward speed for the speed terms [kn]")
    i.add_argument("--kernel-duration", type=float, default=20.0, help="kernel window [s]")
    i.add_argument("--tolerance", type=float, default=0.01,
                   help="state-space fit tolerance, a fraction of each DOF pair's peak")
    i.add_argument("--png", type=Path, default=None, help="figure to write (default: the file's name with .png, in the working folder)")
    return p


def _sea(args, vessel, options):
    from .run import head_sea

    return head_sea(vessel, args.sea or "jonswap", options, height_m=args.height, period_s=args.period, hs_m=args.hs,
                    tp_s=args.tp, gamma=args.gamma, seed=args.seed, accept_cut=args.accept_spectrum_cut)


#: the range of every number ``ses-sim run`` takes (closed; out of it, or not finite, is refused);
#: ``--speed-kn`` is checked by the config's own bound on ``operation.speed_kn`` (``with_value``)
RUN_OPTION_RANGES = {
    "--duration": (1e-3, 1e6), "--dt": (1e-5, 0.1), "--log-rate": (1e-3, 1e4), "--ramp": (0.0, 1e4),
    "--height": (1e-4, 30.0), "--period": (0.1, 60.0), "--hs": (1e-4, 20.0), "--tp": (0.2, 60.0),
    "--gamma": (1.0, 20.0), "--seed": (0, 2**32 - 1),
    "--initial-heave": (-5.0, 5.0), "--initial-pitch": (-20.0, 20.0),
}
#: the ranges of the numbers ``ses-sim rao`` takes
RAO_OPTION_RANGES = {"--n-omega": (1, 1000), "--settle": (0.0, 1e4), "--window-periods": (1, 1000),
                     "--dt": (1e-5, 0.1), "--workers": (1, 1024)}
#: the first bytes of each kind of file a command writes
FILE_MAGIC = {"run log (MCAP)": (b"\x89MCAP0\r\n",), "Rerun recording (.rrd)": (b"RRF2",),
              "PNG figure": (b"\x89PNG",), "hydro file (NetCDF)": (b"\x89HDF", b"CDF"),
              "results (NetCDF)": (b"\x89HDF", b"CDF"), "table (CSV)": (b"model,",)}


def check_output(option: str, path: Path, kind: str, inputs=()) -> None:
    """Refuse, before any work, an output that would destroy something or cannot be written.

    An input of the same command, a folder, a file of another kind (an ``.rrd`` over a
    log, a log over a TOML), a missing or read-only folder.
    """
    from .errors import ConfigError

    if str(path) in ("", "."):
        raise ConfigError(f"{option}: give a file name")
    if path.is_dir():
        raise ConfigError(f"{option}: {path} is a folder: give a file name")
    for source in inputs:
        if source is not None and path.resolve() == Path(source).resolve():
            raise ConfigError(f"{option}: {path} is an input or another output of this command: give another file")
    folder = path.parent
    if not folder.is_dir():
        raise ConfigError(f"{option}: folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise ConfigError(f"{option}: folder {folder} is not writable: give another place")
    if path.exists():
        if not path.is_file():
            raise ConfigError(f"{option}: {path} is not a regular file: give a file name")
        if not os.access(path, os.W_OK):
            raise ConfigError(f"{option}: {path} is read-only: it stays as it is; give another file")
        with open(path, "rb") as f:
            head = f.read(8)
        if head and not head.startswith(FILE_MAGIC[kind]):
            raise ConfigError(f"{option}: {path} exists and is not a {kind}: it would be replaced; "
                              "give another file or remove it")


def check_ranges(args, ranges) -> None:
    """Refuse an option outside its closed range, or not finite (:class:`ConfigError`)."""
    from .errors import ConfigError

    for option, (lo, hi) in ranges.items():
        values = getattr(args, option.removeprefix("--").replace("-", "_"))
        for value in values if isinstance(values, list) else [values]:
            if value is None:
                continue
            finite = isinstance(value, int) or math.isfinite(value)  # a huge int is no float
            if not (finite and lo <= value <= hi):
                raise ConfigError(f"{option}: {value!r} is outside its range [{lo:g}, {hi:g}]: give a value in it")


def _overridden(vessel, args):
    """The vessel with the command line's ``--speed-kn``, ``--ride-control``, ``--restoring``,
    ``--keel-emergence``, ``--water-response`` and ``--seal-water``."""
    from .config import with_value
    from .errors import ConfigError

    if args.speed_kn is not None:
        vessel = with_value(vessel, "operation.speed_kn", float(args.speed_kn), "--speed-kn")
    if args.ride_control is not None:
        if args.ride_control == "on" and not vessel.ride_control.valves:
            raise ConfigError(f"--ride-control on: {vessel.name} has no vent valves: add [[ride_control.valves]] "
                              "to the vessel file")
        vessel = with_value(vessel, "ride_control.enabled", args.ride_control == "on", "--ride-control")
    if args.restoring is not None:
        vessel = with_value(vessel, "hull.restoring", args.restoring, "--restoring")
    if args.keel_emergence is not None:
        vessel = with_value(vessel, "hull.keel_emergence", args.keel_emergence, "--keel-emergence")
    if args.water_response is not None:
        vessel = with_value(vessel, "cushion.water_response", args.water_response, "--water-response")
    if args.seal_water is not None:
        vessel = with_value(vessel, "cushion.seal_water", args.seal_water, "--seal-water")
    return vessel


def _is_acss(name_or_path) -> bool:
    """Whether a vessel argument names an air-cushion supported structure (``kind = "acss"``)."""
    from .config import read_vessel_file, vessel_kind

    return vessel_kind(read_vessel_file(name_or_path)[1]) == "acss"


#: `ses-sim run` options an air-cushion supported structure takes (the others are a ship's)
ACSS_RUN_OPTIONS = ("sea", "height", "period", "hs", "tp", "gamma", "seed", "accept_spectrum_cut", "duration",
                    "dt", "log_rate", "ramp", "out", "initial_heave", "initial_pitch", "quiet")


def _is_barge_data(path: Path) -> bool:
    """Whether a NetCDF file holds a barge's coupled walls-and-lid data (not a ship's hull data)."""
    from .hydro.dataset import read_hydro

    try:
        return "air_volume_change" in read_hydro(path)
    except (OSError, ValueError):
        return False


def _log_kind(path: Path) -> str:
    """The kind of craft a run log records ("ses" for a ship; also when it cannot be read: the
    command's own reading says what is wrong)."""
    from .mcap_log import LogFileError, read_metadata

    try:
        return read_metadata(path).get("vessel", {}).get("kind", "ses")
    except LogFileError:
        return "ses"


def _cmd_run_acss(args) -> int:
    """`ses-sim run` of an air-cushion supported structure: calm water, a regular or an irregular head sea
    at zero speed."""
    from .acss import acss_case_from_log, acss_summary, read_acss_data, run_acss

    if args.from_log is not None:                   # the log's case; only --out and --quiet apply
        case = acss_case_from_log(args.from_log)
        vessel = case.vessel
        out = args.out if args.out is not None else Path(f"{vessel.name}.mcap")
        check_output("--out", out, "run log (MCAP)", inputs=(args.from_log, vessel.hydro_path()))
        data, sha256 = read_acss_data(vessel)
        sea, duration, dt, ramp, initial, rate = (case.sea, case.duration_s, case.dt_s, case.ramp_s, case.initial,
                                                  case.log_rate_hz)
    else:
        vessel, out, data, sha256, sea, initial = _acss_case_of_args(args)
        duration, dt, ramp, rate = args.duration, args.dt, args.ramp if sea.n_components else 0.0, args.log_rate
    run = run_acss(vessel, sea, duration, dt, ramp_s=ramp, initial=initial, log_path=out, log_rate_hz=rate,
                   data=(data, sha256))
    if run.status == "interrupted":                 # Ctrl-C, as anywhere else in the CLI
        print(f"ses-sim: interrupted: {run.message} (the log up to it: {out})", file=sys.stderr)
        return 130
    if run.status != "completed":
        print(f"ses-sim: error: {run.message} (the log up to it: {out})", file=sys.stderr)
        return 2
    print(acss_summary(vessel, run, after_s=ramp))
    print(f"log written: {out}")
    return 0


def _acss_case_of_args(args):
    """The barge, its log path, data, sea and free-decay start of ``ses-sim run``'s options."""
    from . import waves
    from .acss import read_acss_data, static_deflection
    from .acss_config import load_acss
    from .errors import ConfigError
    from .run import RunOptions, cut_irregular_sea

    defaults = vars(_parser().parse_args(["run"]))
    ship_only = [k for k, v in vars(args).items() if k in defaults and k not in ACSS_RUN_OPTIONS
                 and k != "vessel" and v != defaults[k]]
    if ship_only:
        option = "--" + ship_only[0].replace("_", "-")
        raise ConfigError(f"{option}: not an option of an air-cushion supported structure (a ship's); it takes "
                          "--sea, --height, --period, --hs, --tp, --gamma, --seed, --accept-spectrum-cut, "
                          "--duration, --dt, --log-rate, --ramp, --initial-heave, --initial-pitch, --out, --from")
    args.sea = args.sea or "calm"
    check_ranges(args, RUN_OPTION_RANGES)
    vessel = load_acss(args.vessel)
    out = args.out if args.out is not None else Path(f"{vessel.name}.mcap")
    check_output("--out", out, "run log (MCAP)", inputs=(vessel.source_path, vessel.hydro_path()))
    data, sha256 = read_acss_data(vessel)
    g = vessel.environment.g_m_s2
    if args.sea in ("calm", "regular"):
        sea = waves.calm() if args.sea == "calm" else waves.regular(args.height, args.period, g=g)
    else:
        sea = cut_irregular_sea(args.sea, args.hs, args.tp, args.gamma, args.seed,
                                RunOptions(duration_s=args.duration, dt_s=args.dt), 0.0, g,
                                float(data.omega.max()), args.accept_spectrum_cut)
    initial: dict[str, float] = {}
    for dof, value in (("Heave", args.initial_heave), ("Pitch", math.radians(args.initial_pitch))):
        if value != 0.0:  # released from the static deflection under a load on the DOF
            for name, v in static_deflection(data, dof, value).items():
                initial[name] = initial.get(name, 0.0) + v
    return vessel, out, data, sha256, sea, initial


def _run_case(args):
    """The vessel, sea and options of ``ses-sim run`` from its arguments (or from ``--from``)."""
    from dataclasses import replace

    from .config import load_vessel
    from .errors import ConfigError
    from .run import RunOptions, case_from_log

    if args.from_log is not None:
        if not args.from_log.is_file():
            raise ConfigError(f"--from: {args.from_log}: no such log file")
        vessel, sea, options = case_from_log(args.from_log)
        return vessel, sea, replace(options, progress=not args.quiet, keep_traces=False)
    vessel = load_vessel(args.vessel)
    check_ranges(args, RUN_OPTION_RANGES)
    vessel = _overridden(vessel, args)
    options = RunOptions(duration_s=args.duration, dt_s=args.dt, log_rate_hz=args.log_rate, ramp_s=args.ramp,
                         initial_heave_m=args.initial_heave, initial_pitch_rad=math.radians(args.initial_pitch),
                         radiation_memory=not args.no_memory, progress=not args.quiet, keep_traces=False)
    try:
        options.steps()
    except ValueError as err:
        raise ConfigError(f"--duration/--dt/--log-rate: {err}") from None
    return vessel, _sea(args, vessel, options), options


def _cmd_run(args) -> int:
    from .equilibrium import equilibrium_of
    from .errors import ConfigError
    from .run import COMPLETED, STOPPED, simulate
    from .summary import summary_table

    acss = _log_kind(args.from_log) == "acss" if args.from_log is not None else _is_acss(args.vessel)
    if acss:
        return _cmd_run_acss(args)
    vessel, sea, options = _run_case(args)
    out = args.out if args.out is not None else Path(f"{vessel.name}.mcap")
    check_output("--out", out, "run log (MCAP)", inputs=(vessel.source_path, vessel.hydro_path(), args.from_log))
    mode = None
    if args.rerun is not None:
        from .replay import default_mode

        mode = default_mode() if args.rerun == "auto" else args.rerun
        if mode == "save":
            check_output("--rerun save", out.with_suffix(".rrd"), "Rerun recording (.rrd)",
                         inputs=(out, vessel.source_path, vessel.hydro_path(), args.from_log))
    equilibrium = equilibrium_of(vessel)
    live = None
    if mode is not None:
        from .replay import LiveRerun

        live = LiveRerun(vessel, equilibrium, sea, options.ramp_s,
                         save_path=out.with_suffix(".rrd") if mode == "save" else None)
    try:
        result = simulate(vessel, sea, options, log_path=out, on_block=None if live is None else live.send,
                          equilibrium=equilibrium)
    except OSError as err:  # a full disk, a folder gone: say where, and what is kept
        raise ConfigError(f"--out: {out}: {err.strerror or err}: the log written so far is kept, readable up to "
                          "its last complete chunk") from None
    finally:
        if live is not None:
            live.close()
    if result.status == STOPPED:  # Ctrl-C, as anywhere else in the CLI
        print(f"ses-sim: interrupted: {result.message}", file=sys.stderr)
        return 130
    if result.status != COMPLETED:
        print(f"ses-sim: error: {result.message}", file=sys.stderr)
        return 2
    print(summary_table(result))
    print(f"log written: {out}")
    if live is not None and live.save_path is not None:
        print(f"rerun recording written: {live.save_path}")
    return 0


def _cmd_rao(args) -> int:
    import numpy as np

    from .hydro.complex_values import merge_complex
    from .analysis.plots import RAO_PANELS, barge_rao_panels, plot_raos, rao_table
    from .analysis.rao import (RaoOptions, default_frequencies, default_steepness, rao_set, settle_channels,
                               wave_frequency_of)
    from .config import load_vessel
    from .errors import ConfigError

    check_ranges(args, {**RAO_OPTION_RANGES, "--omega-e": (1e-3, 100.0), "--steepness": (1e-5, 0.44)})
    barge = _is_acss(args.vessel)
    if barge:
        from .acss_config import load_acss

        vessel = load_acss(args.vessel)
        for option in ("speed_kn", "ride_control", "restoring", "keel_emergence", "water_response", "seal_water"):
            if getattr(args, option) is not None:
                raise ConfigError(f"--{option.replace('_', '-')}: {vessel.name} is an air-cushion supported "
                                  "structure (zero speed, closed cushions): leave the option out")
    else:
        vessel = _overridden(load_vessel(args.vessel), args)
    prefix = args.out if args.out is not None else Path(f"{vessel.name}_rao")
    # the linear model alone and a whole set have their own names: neither replaces the other's
    stem = f"{prefix}_linear" if args.linear else f"{prefix}"
    paths = {"nc": Path(f"{stem}.nc"), "csv": Path(f"{stem}.csv"), "png": Path(f"{stem}.png")}
    inputs = (vessel.source_path, vessel.hydro_path())
    for key, kind in (("nc", "results (NetCDF)"), ("csv", "table (CSV)"), ("png", "PNG figure")):
        check_output("--out", paths[key], kind, inputs=inputs)
    g = vessel.environment.g_m_s2
    if args.omega_e is not None:
        lo, hi = args.omega_e
        if not lo < hi:
            raise ConfigError(f"--omega-e: {lo:g} {hi:g}: give MIN < MAX")
        omega = wave_frequency_of(np.linspace(lo, hi, args.n_omega), vessel.speed_m_s, g)
    else:
        omega = default_frequencies(vessel, args.n_omega)
    linear_split = _barge_linear_rao(vessel, omega, args.dt) if barge else _ship_linear_rao(vessel, omega)
    linear = merge_complex(linear_split)
    td = None
    if args.linear:
        linear_split.to_netcdf(paths["nc"])
    else:
        options = RaoOptions(settle_s=args.settle, window_periods=args.window_periods, dt_s=args.dt)
        steepness = args.steepness if args.steepness is not None else default_steepness(vessel)
        td_split = rao_set(vessel, omega, steepness, options, workers=args.workers, progress=not args.quiet)
        # one file: the time-domain set at its root, the linear model of the same frequencies in group "linear"
        td_split.to_netcdf(paths["nc"])
        linear_split.to_netcdf(paths["nc"], mode="a", group="linear")
        td = merge_complex(td_split)
    if barge:
        cushions = vessel.structure().cushion_names
        channels = ("heave", "pitch", *(f"p_{c}" for c in cushions), "heave_acceleration")
        panels, title = barge_rao_panels(cushions), f"{vessel.name}, head seas (zero speed)"
    else:
        channels = ("heave", "pitch", "p_cushion", "p_bag", "acc_bow", "acc_cg", "acc_stern")
        panels, title = RAO_PANELS, f"{vessel.name} at {vessel.operation.speed_kn:g} kn, head seas"
    rao_table(td, linear, channels).to_csv(paths["csv"], index=False)
    plot_raos(td, linear, paths["png"], title, panels)
    if td is not None:
        failed = int((td.status != "completed").sum())
        unsettled = int((~td.settled & (td.status == "completed")).sum())
        print(f"{td.status.size} cases: {td.status.size - failed} completed, {failed} failed or stopped, "
              f"{unsettled} not settled (first harmonics of {', '.join(settle_channels(vessel))} still changing)")
        for i in np.flatnonzero((td.status != "completed").values.ravel())[:5]:
            print(f"  {td.message.values.ravel()[i]}")
    print(f"written: {paths['nc']}" + ("" if args.linear else " (the linear model in its group 'linear')"))
    print(f"written: {paths['csv']}, {paths['png']}")
    return 0


def _ship_linear_rao(vessel, omega):
    from .analysis.linear import linear_rao

    return linear_rao(vessel, omega, above_data="tail")


def _barge_linear_rao(vessel, omega, dt_s: float):
    """The barge's linear model at ``omega`` (within its data's frequencies: there are no assumed tails)."""
    from .acss import acss_linear_rao, cached_acss_model, read_acss_data
    from .errors import ConfigError

    data, sha256 = read_acss_data(vessel)
    lo, hi = float(data.omega.min()), float(data.omega.max())
    if omega.min() < lo * (1 - 1e-9) or omega.max() > hi * (1 + 1e-9):
        raise ConfigError(f"--omega-e: {omega.min():.3g}-{omega.max():.3g} rad/s is outside the coupled data's "
                          f"{lo:.3g}-{hi:.3g} rad/s: give a range within it")
    return acss_linear_rao(cached_acss_model(vessel, data, sha256, dt_s), omega)


def _cmd_stats(args) -> int:
    from .analysis.plots import plot_spectra
    from .analysis.statistics import statistics_of
    from .errors import ConfigError
    from .mcap_log import read_log
    from .run import case_from_log

    if not args.log.is_file():
        raise ConfigError(f"{args.log}: no such log file")
    barge = _log_kind(args.log) == "acss"
    stations = {}
    for item in args.station:
        name, _, x = item.partition("=")
        try:
            stations[name.strip()] = float(x)
        except ValueError:
            raise ConfigError(f"--station: {item!r} is not NAME=X (x in m, forward positive)") from None
        if not (name.strip() and math.isfinite(stations[name.strip()])):
            raise ConfigError(f"--station: {item!r} is not NAME=X (x in m, forward positive)")
    png = args.png if args.png is not None else Path(args.log.stem + "_stats.png")
    check_output("--png", png, "PNG figure", inputs=(args.log,))
    if args.nc is not None:
        check_output("--nc", args.nc, "results (NetCDF)", inputs=(args.log, png))
    if barge:  # its bow, middle and stern as stations, where a ship logs its accelerations
        from .acss import acss_case_from_log
        from .analysis.statistics import barge_channels, barge_stations

        case = acss_case_from_log(args.log)
        vessel, sea, ramp_s = case.vessel, case.sea, case.ramp_s
        stations, channels = {**barge_stations(vessel), **stations}, barge_channels(vessel)
    else:
        from .analysis.statistics import DEFAULT_CHANNELS

        vessel, sea, options = case_from_log(args.log)
        ramp_s, channels = options.ramp_s, DEFAULT_CHANNELS
    after = args.after if args.after is not None else ramp_s + 30.0
    check_ranges(args, {"--after": (0.0, 1e7), "--segment": (1e-2, 1e6)})
    traces = read_log(args.log)
    stats = statistics_of(traces, vessel, sea, after, stations, channels, segment_s=args.segment,
                          linear=not args.no_linear)
    if sea.parameters.get("method") == "equal_weight":
        print("note: the sea has one component per equal-energy bin: where an RAO varies within a bin the "
              "response spectrum is lumpy about |RAO|² S (a finer sea: waves.irregular(..., n_components=N))")
    units = {n: traces[n].attrs.get("units", "") for n in stats.channel.values if n in traces}
    units.update({n: "m/s^2" for n in stations})
    print(f"{vessel.name}, {stats.attrs['record_s']:.0f} s from t = {after:g} s, Welch segments of "
          f"{stats.attrs['segment_s']:.0f} s (ν = {stats.attrs['degrees_of_freedom']:.0f})")
    print(f"  {'channel':18s} {'units':8s} {'mean':>11s} {'RMS σ':>11s} {'4σ':>11s} {'max |x-mean|':>12s} "
          f"{'Tz [s]':>7s} {'Wk RMS':>8s} {'VDV':>7s} {'MSDV':>7s}")
    for name in stats.channel.values:
        c = stats.sel(channel=name)
        iso = (f" {float(c.iso_wk_rms):8.3f} {float(c.vdv):7.3f} {float(c.msdv):7.3f}"
               if math.isfinite(float(c.iso_wk_rms)) else "")
        print(f"  {name:18s} {units.get(name, ''):8s} {float(c['mean']):11.4g} {float(c.rms):11.4g} "
              f"{float(c.significant):11.4g} {float(c.max_excursion):12.4g} {float(c.tz_s):7.2f}{iso}")
    print("  (accelerations: ISO 2631-1 W_k RMS [m/s²], VDV [m/s^1.75] over the record; MSDV [m/s^1.5] with W_f)")
    plot_spectra(stats, png, f"{vessel.name} at {stats.attrs['speed_kn']:g} kn: response spectra", units)
    print(f"written: {png}")
    if args.nc is not None:
        stats.to_netcdf(args.nc)
        print(f"written: {args.nc}")
    return 0


def _cmd_sweep(args) -> int:
    from concurrent.futures.process import BrokenProcessPool

    from .errors import ConfigError
    from .sweeps.report import indices, markdown_report, plot_indices
    from .sweeps.runner import read_store, run_study
    from .sweeps.study import builtin_studies, design_matrix, load_study

    if args.list:
        for name in builtin_studies():
            print(f"{name:28s} {load_study(name).description}")
        return 0
    if args.study is None:
        raise ConfigError("sweep: give a study file or a built-in study name (`ses-sim sweep --list`)")
    check_ranges(args, {"--workers": (1, 1024)})
    study = load_study(args.study)
    store = args.store if args.store is not None else Path(f"{study.name}_study")
    if store.exists() and not store.is_dir():
        raise ConfigError(f"--store: {store} is a file: give a folder")
    n_cases = len(design_matrix(study))
    try:
        table = run_study(study, store, workers=args.workers, scheduler=args.scheduler, resume=args.resume,
                          progress=not args.quiet)
    except KeyboardInterrupt:
        print(f"ses-sim: interrupted: {len(read_store(store))} of {n_cases} cases are stored in {store}; "
              f"`ses-sim sweep {args.study} --store {store} --resume` runs the rest", file=sys.stderr)
        return 130
    except BrokenProcessPool:
        raise ConfigError(f"sweep: a worker process died: {len(read_store(store))} of {n_cases} cases are stored in "
                          f"{store}; `--resume` runs the rest") from None
    result = indices(study, table)
    figure = plot_indices(study, result, store / "indices.png")
    report = store / "report.md"
    report.write_text(markdown_report(study, table, result, figure))
    status = table["status"].value_counts().to_dict()
    print(f"{study.name}: {len(table)} of {n_cases} cases stored in {store} "
          f"({', '.join(f'{n} {k}' for k, n in status.items())})")
    print(f"written: {report}" + (f", {figure}" if figure is not None else ""))
    return 0


def _cmd_replay(args) -> int:
    from .errors import ConfigError
    from .replay import default_mode

    if not args.log.is_file():
        raise ConfigError(f"{args.log}: no such log file")
    if _log_kind(args.log) == "acss":
        from .acss_replay import acss_replay as replay     # the barge's scene, the same modes
    else:
        from .replay import replay
    if args.save is not None:
        check_output("--save", args.save, "Rerun recording (.rrd)", inputs=(args.log,))
        mode = "save"
    elif args.serve:
        mode = "serve"
    elif args.spawn:
        mode = "spawn"
    else:
        mode = default_mode()
    out = replay(args.log, mode=mode, save_path=args.save)
    if out is not None:
        print(f"rerun recording written: {out} (open it with `rerun {out}`)")
    return 0


def _cmd_vessels(args) -> int:
    from .acss_config import load_acss
    from .config import builtin_vessels, load_vessel

    for name in builtin_vessels(None):
        print(f"{name:12s} {(load_acss if _is_acss(name) else load_vessel)(name).description}")
    return 0


def _cmd_show(args) -> int:
    from .config import load_vessel, vessel_toml_text
    from .equilibrium import solve_equilibrium
    from .model import assemble
    from .summary import equilibrium_table

    if _is_acss(args.vessel):
        from .acss_config import load_acss
        from .hydro.acss_barge import barge_particulars

        vessel = load_acss(args.vessel)
        print(vessel.source_text)
        print("\n".join(f"{k:<24}{v:.6g}" for k, v in barge_particulars(vessel.structure()).items()))
        return 0
    vessel = load_vessel(args.vessel)
    print(vessel_toml_text(vessel))
    print(equilibrium_table(solve_equilibrium(assemble(vessel))))
    return 0


def _check_build_target(target: Path, source_path) -> None:
    """Refuse a hydro build that would write into the installed package or over its input."""
    from .config import is_builtin
    from .errors import ConfigError

    if is_builtin(target):  # a built-in vessel's own file, or a copy's pointing at it
        raise ConfigError(f"--out: {target} is a built-in vessel's data file, shipped with the package, and is not "
                          "rebuilt in place: give --out FILE.nc elsewhere (and point hydro.file of a copy of the "
                          "vessel file at it)")
    check_output("--out", target, "hydro file (NetCDF)", inputs=(source_path,))


def _cmd_hydro(args) -> int:
    from .config import load_vessel
    from .errors import ConfigError
    from .hull import build_hull_hydrodynamics

    if args.hydro_command == "build":
        try:
            import capytaine  # noqa: F401  (the BEM; an optional extra)
        except ImportError:
            raise ConfigError("hydro build: the BEM needs Capytaine, which is not installed: "
                              "pip install \"ses-sim[bem]\", or \".[bem]\" in a source tree (running a vessel with a hydro file does not need it)") from None
        if _is_acss(args.vessel):
            from .acss import build_acss_data
            from .acss_config import load_acss

            vessel = load_acss(args.vessel)
            target = args.out if args.out is not None else vessel.hydro_path()
            if target is None:
                raise ConfigError(f"hydro build {args.vessel}: give --out FILE.nc, or hydro.file in the vessel file")
            _check_build_target(Path(target), vessel.source_path)
            print(f"hydro data written: {build_acss_data(vessel, target)}")
            return 0
        vessel = load_vessel(args.vessel)
        target = args.out if args.out is not None else vessel.hydro_path()
        if target is not None:  # checked before the minutes of BEM
            _check_build_target(Path(target), vessel.source_path)
        out = build_hull_hydrodynamics(vessel, args.out)
        print(f"hydro data written: {out}")
        return 0
    if args.hydro_command == "inspect":
        from .errors import HydroDataError
        from .hydro.inspection import inspect_hydro

        for option, (lo, hi) in {"--kernel-duration": (0.5, 600.0), "--tolerance": (1e-4, 0.5),
                                 "--speed-kn": (0.0, 100.0)}.items():
            value = getattr(args, option.removeprefix("--").replace("-", "_"))
            if not (math.isfinite(value) and lo <= value <= hi):
                raise ConfigError(f"{option}: {value!r} is outside its range [{lo:g}, {hi:g}]: give a value in it")
        # by default in the working folder: the input may be inside the installed package
        if args.speed_kn != 0.0 and args.file.is_file() and _is_barge_data(args.file):
            raise ConfigError("--speed-kn: a barge's coupled data are at zero speed: leave --speed-kn out")
        png = args.png if args.png is not None else Path(args.file.stem + ".png")
        check_output("--png", png, "PNG figure", inputs=(args.file,))
        try:
            print(inspect_hydro(args.file, png, speed_m_s=args.speed_kn * 1852.0 / 3600.0,
                                kernel_duration_s=args.kernel_duration, tolerance=args.tolerance))
        except (FileNotFoundError, ValueError) as err:
            raise HydroDataError(f"{args.file}: {str(err).splitlines()[0]}") from None
        return 0
    print("usage: ses-sim hydro build VESSEL [--out FILE.nc] | ses-sim hydro inspect FILE.nc", file=sys.stderr)
    return 2


def _configure_logging(args) -> None:
    """Library modules log through ``logging``; the CLI shows warnings, ``-v`` info, ``--debug`` everything."""
    import logging

    level = logging.DEBUG if args.debug else logging.INFO if args.verbose else logging.WARNING
    logging.basicConfig(level=level, format="ses-sim: %(name)s: %(message)s" if args.debug else "ses-sim: %(message)s")


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.command is None:
        args = _parser().parse_args(["run"] + list(argv or []))
    from .errors import SesSimError

    _configure_logging(args)
    commands = {"run": _cmd_run, "vessels": _cmd_vessels, "show": _cmd_show, "hydro": _cmd_hydro,
                "replay": _cmd_replay, "rao": _cmd_rao, "stats": _cmd_stats, "sweep": _cmd_sweep}
    try:
        return commands[args.command](args)
    except BrokenPipeError:  # `ses-sim show ses35 | head`: the reader has all it wants
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except (SesSimError, OSError) as err:
        if args.debug:
            import traceback

            traceback.print_exc()
        if isinstance(err, OSError):  # a full disk, a folder gone, permissions: one line too
            err = f"{err.filename or 'writing an output file'}: {err.strerror or err}"
        print(f"ses-sim: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("ses-sim: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
