"""`umpcosim` command line."""
from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

from .errors import Interrupted, OutputError
from .master import ALGORITHMS, SimulationError
from .ssp import SSPError, xs_double, xs_int


def _fmt_summary(s: dict) -> str:
    from .design import format_design
    from .runner import _angle_text
    f, m, a = s["final"], s["mean_last_100s"], s["amplitude_last_100s"]
    deg = 180 / math.pi
    window = s.get("summary_window", "last 100 s")
    return "\n".join([
        f"case {s['case']}: {s['stop_time']:g} s at {s['step_size']:g} s ({s['algorithm']}) in {s['wall_time_s']:.2f} s wall",
        f"  final X = {f['platform.x']:.3f} m, Y = {f['platform.y']:.3f} m, Z = {f['platform.z'] * 1e3:.2f} mm",
        f"  {window}: roll mean {_angle_text(m['platform.roll'])}, amplitude {a['platform.roll'] * deg:.3f} deg; "
        f"yaw mean {_angle_text(m['platform.yaw'])}; pitch mean {_angle_text(m['platform.pitch'])}",
        *_tension_text(m, a),
        *_line_text(s.get("line")),
        *_most_loaded_text(s),
        *(f"  {line}" for line in (format_design(s["design"], whole=s.get("design_whole_run"))
                                   if s.get("design") else [])),
        f"  written to {s['out']}/ ({', '.join(sorted(p.name for p in Path(s['out']).iterdir() if p.is_file()))})",
    ])


def _tension_text(mean: dict, amplitude: dict) -> list[str]:
    """The top tension's mean and amplitude over the summary window: of the one line, or of each."""
    lines = [c[:-len(".top_tension")] for c in mean if c.endswith(".top_tension")]
    if len(lines) == 1:
        c = f"{lines[0]}.top_tension"
        return [f"  top tension mean {mean[c]:.1f} N, amplitude {amplitude[c]:.1f} N"]
    return ["  top tension mean (amplitude): " + ", ".join(
        f"{inst} {mean[f'{inst}.top_tension']:.1f} N ({amplitude[f'{inst}.top_tension']:.1f} N)" for inst in lines)]


def _most_loaded_text(s: dict) -> list[str]:
    """With several lines, which one the design lines below are of."""
    if not s.get("design_lines") or not s.get("design"):
        return []
    return [f"  the design lines are of the most loaded line, {s['design']['line']} (of {len(s['design_lines'])}; "
            f"the whole run's: {s['design_whole_run']['line']}); each line's are in summary.json's design_lines"]


def _line_text(line: dict | None) -> list[str]:
    """The printed line of a catalogue line type (none for the paper's line)."""
    if not line or line["nominal_diameter_m"] is None:
        return []
    return [f"  line: {line['line_type']} {line['nominal_diameter_m'] * 1e3:g} mm (MoorPy's database): "
            f"{line['mass_per_length_kg_m']:.4g} kg/m, wet {line['wet_weight_N_m']:.4g} N/m, diameter "
            f"{line['diameter_m'] * 1e3:.4g} mm, EA {line['axial_stiffness_N']:.4g} N, MBL {line['breaking_load_N']:.4g} N"]


def _warning_lines(warnings) -> list[str]:
    """One line per instance and kind of FMU warning (Simulation.fmu_warnings): the first
    message, how often it was logged and when first; not those said already before the run (the
    cache of compiled code that cannot be written, which every FMU logs too)."""
    from .runner import SAID
    lines = []
    for w in warnings or ():
        if w["message"] in SAID:
            continue
        n = w["count"]
        when = f", first at t = {w['first_time_s']:g} s" if w.get("first_time_s") is not None else ""
        text = " ".join(str(w["message"]).split())          # one line, whatever the FMU wrote
        lines.append(f"umpcosim: warning: {w['instance']}: {text} (logged {n} time{'s' if n != 1 else ''}{when})")
    return lines


def _finished(summary: dict) -> int:
    """Print a finished run's summary, and its FMU warnings on stderr."""
    _say(_fmt_summary(summary))
    for line in _warning_lines(summary.get("warnings")):
        _say(line, err=True)
    return 0


def _sweep(args) -> int:
    """umpcosim sweep. Exit status: 0 every case ok; 1 some cases failed (the case itself: a
    bad value, a diverging cable); 2 a usage error; 3 the sweep could not go on or finish (no or
    a lost scheduler, a case folder, sweep.csv or a plot that could not be written); 130 Ctrl-C
    (143 SIGTERM, 129 SIGHUP).
    Re-running the same command resumes."""
    from .sweep import UNFINISHED, SweepInterrupted, SweepStopped, parse_grid, run_sweep
    from .runner import check_names
    check_names(args.out)
    if args.workers != 0:
        _need_dask()
    code, stop = 0, None
    try:
        rows = run_sweep(parse_grid(args.grid), out=args.out, case=args.case, sets=args.set, stop_time=args.stop_time,
                         step=args.step, algorithm=args.algorithm, output_interval=args.output_interval,
                         workers=args.workers, scheduler=args.scheduler, case_plots=not args.no_case_plots,
                         resume=not args.rerun, overwrite=args.overwrite, dashboard=args.dashboard,
                         rotor=args.rotor, start=args.start, settle=args.settle, mooring=args.mooring)
    except (SweepStopped, SweepInterrupted) as e:
        rows, code, stop = e.rows, e.code, str(e)
    except KeyboardInterrupt:
        from . import interrupt
        _say(f"umpcosim: {interrupt.what()}", err=True)
        return interrupt.exit_status()
    deg = 180 / math.pi
    width = max((len(r["case"]) for r in rows), default=0)
    for r in rows:
        if r["status"] == "ok":
            when = "reused" if r["reused"] else f"{r['wall_time_s']:.1f} s"
            power = r.get("design.power_mean_W", math.nan)      # the turbine's only
            _say(f"{r['case']:<{width}}  ok     final X {r['final.platform.x']:7.3f} m, mean roll "
                  f"{r['mean.platform.roll'] * deg:6.3f} deg, top tension {r['mean.cable.top_tension']:7.1f} N"
                  + (f", power {power:7.1f} W" if isinstance(power, float) and math.isfinite(power) else "")
                  + f"  ({when})")
        else:
            _say(f"{r['case']:<{width}}  {r['status']:<6} {r['error']}")
    failed = sum(r["status"] == "error" for r in rows)
    unfinished = sum(r["status"] == UNFINISHED for r in rows)
    if rows:
        _say(f"{len(rows)} cases, {failed} failed" + (f", {unfinished} unfinished" if unfinished else "")
              + f"; table {args.out}/sweep.csv" + ("" if stop else f", plots in {args.out}/"))
    if stop:
        _say(f"umpcosim: {stop}", err=True)
        return code
    return 1 if failed else 0


def _need_dask() -> None:
    """SimulationError naming the extra to install when Dask's distributed scheduler is missing
    (a sweep on a cluster; --workers 0 runs the cases here without it)."""
    try:
        import dask  # noqa: F401
        import distributed  # noqa: F401
    except ModuleNotFoundError as e:
        if (e.name or "").split(".")[0] not in ("dask", "distributed"):
            raise
        raise SimulationError(f"umpcosim sweep runs its cases on Dask, which this Python cannot import ({e.name}): "
                              "install the sweep extra (pip install 'umpcosim[sweep]'), or pass --workers 0 to run "
                              "them here, one after another") from None


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage error in one line (and exit status 2)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _argument(cast, noun: str, ok, need: str, unit: str = ""):
    """An argparse type: text cast to a number (else "'x' is not NOUN", with a hint: ssp.xs_double
    and ssp.xs_int, as a --set value is read) that ok() accepts (else "'x' must be NEED")."""
    def parse(text: str):
        try:
            value = cast(text)
        except ValueError:
            from .parameters import number_hint
            raise argparse.ArgumentTypeError(f"{text!r} is not {noun}{number_hint(text, unit)}") from None
        if not ok(value):
            raise argparse.ArgumentTypeError(f"{text!r} must be {need}")
        return value
    return parse


# the time options: positive, finite seconds; --rtol in (0, 1); --workers 0 or more
_seconds = _argument(xs_double, "a number of seconds", lambda v: math.isfinite(v) and v > 0,
                     "a positive, finite number of seconds", "s")
_settle = _argument(xs_double, "a number of seconds", lambda v: math.isfinite(v) and v >= 0,
                    "a finite number of seconds, 0 or more", "s")
_tolerance = _argument(xs_double, "a number", lambda v: math.isfinite(v) and 0 < v < 1,
                       "a number between 0 and 1 (exclusive)")
_count = _argument(xs_int, "a whole number", lambda v: v >= 0, "0 (serial, in this process) or more")


def _version() -> str:
    try:
        from importlib.metadata import version
        return version("umpcosim")
    except Exception:  # noqa: BLE001 - running from a checkout that is not installed
        from .packed.slave import ComponentSlave
        return ComponentSlave.version


def parser() -> argparse.ArgumentParser:
    from .parameters import case_names
    from .runner import DEFAULT_CASE, DEFAULT_MOORING, DEFAULT_ROTOR, MOORINGS, ROTORS

    ap = _Parser(prog="umpcosim", description="Co-simulation of an underwater moored platform "
                 "with a current turbine (three FMUs, one SSP, an fmpy master).",
                 epilog="exit status: 0 done; 1 the run could not finish (physics, a full disk; the results so far "
                        "are kept); 2 a usage error (nothing was run); 130 interrupted (Ctrl-C; 143 SIGTERM, 129 SIGHUP)")
    ap.add_argument("--version", action="version", version=f"umpcosim {_version()}")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def case_options(p, step_help="macro step in s (default: the SSD's, 0.05)"):
        p.add_argument("--case", default=DEFAULT_CASE, help=f"named case in ssp/cases (default {DEFAULT_CASE}; "
                       f"one of {', '.join(case_names())}), or the path of an .ssv parameter file (PATH/NAME.ssv: "
                       "results in runs/NAME)")
        p.add_argument("--set", action="append", default=[], metavar="INSTANCE.VARIABLE=VALUE",
                       help="override a parameter; a bare name (current_speed=0.386) sets it on every FMU that has "
                            "it; the value is read as the variable's type (Boolean: true/false, yes/no, on/off, 1/0)")
        p.add_argument("--stop-time", type=_seconds, default=None, metavar="S",
                       help="end time in s (default: the SSD's, 600)")
        p.add_argument("--step", type=_seconds, default=None, metavar="H", help=step_help)
        p.add_argument("--rotor", choices=list(ROTORS), default=DEFAULT_ROTOR,
                       help="the rotor: the paper's prescribed loads (Rotor.fmu, ssp/SystemStructure.ssd) or the "
                            "physical turbine (Turbine.fmu, ssp/variants/turbine/SystemStructure.ssd); default "
                            f"{DEFAULT_ROTOR}")
        mooring_option(p)

    def mooring_option(p, what="the mooring"):
        p.add_argument("--mooring", default=DEFAULT_MOORING, metavar="|".join(MOORINGS) + "|DIR",
                       help=f"{what}: {', '.join(MOORINGS)} (docs/mooring.md; default {DEFAULT_MOORING}), or a "
                            "folder holding a SystemStructure.ssd (umpcosim import-moordyn writes one)")

    def start_option(p):
        p.add_argument("--start", choices=("paper", "equilibrium"), default="paper",
                       help="paper (default): the initial pose, the cable a straight line; equilibrium: the "
                            "quasi-static equilibrium at the rotor's mean loads (no snap load at t = 0)")

    def settle_option(p):
        p.add_argument("--settle", type=_settle, default=None, metavar="S",
                       help="the design block's steady window starts S s after the start (0 <= S < the run's "
                            "length; default min(600 s, half the run): docs/outputs.md)")

    def out_options(p, default):
        p.add_argument("--out", default=None, metavar="DIR", help=f"output folder (default {default} under the "
                       "current folder); it must not hold another run's files")
        p.add_argument("--overwrite", action="store_true",
                       help="replace the files of an earlier run in --out (other files are left alone)")
        p.add_argument("--no-plots", action="store_true", help="skip trajectory.png and cable_shape.png")

    run = sub.add_parser("run", help="run a case and write results.csv, summary.json and plots")
    case_options(run)
    run.add_argument("--algorithm", choices=ALGORITHMS, default="gauss-seidel", help="coupling (default gauss-seidel)")
    run.add_argument("--output-interval", type=_seconds, default=None, metavar="S",
                     help="a row in results.csv every S s, a whole number of steps (default: every step); "
                          "the stop time is always the last row")
    out_options(run, "runs/CASE, runs/CASE-turbine with --rotor turbine, runs/CASE-equilibrium with --start "
                "equilibrium,")
    start_option(run)
    settle_option(run)
    run.add_argument("--checkpoint-every", type=_seconds, default=None, metavar="S",
                     help="save the FMU states and the master's position every S s of simulated time, a whole "
                          "number of output intervals (DIR/checkpoint.ump), so that --resume can continue a killed run")
    run.add_argument("--no-space-check", action="store_true",
                     help="run even if results.csv, as estimated before the run, would not fit the free space "
                          "of --out's file system")
    run.add_argument("--resume", default=None, metavar="DIR",
                     help="continue the checkpointed run in DIR (its own settings; other options ignored)")
    ref = sub.add_parser("reference", help="the same case as one ODE in one process (no FMI), "
                         "integrated at tight tolerance; same outputs as run")
    case_options(ref, step_help="output interval in s (default 0.05)")
    ref.add_argument("--rtol", type=_tolerance, default=1e-8, help="relative tolerance of Radau (default 1e-8)")
    ref.add_argument("--no-space-check", action="store_true",
                     help="integrate even if results.csv, as estimated, would not fit the free space of --out's "
                          "file system")
    out_options(ref, "runs/CASE_reference, runs/CASE-turbine_reference and so on for the variants,")
    start_option(ref)
    md = sub.add_parser("modes", help="natural periods and damping ratios about the equilibrium (modes.json)")
    md.add_argument("--case", default=DEFAULT_CASE, help=f"named case in ssp/cases (default {DEFAULT_CASE}), "
                    "or the path of an .ssv parameter file, as for run")
    md.add_argument("--set", action="append", default=[], metavar="INSTANCE.VARIABLE=VALUE",
                    help="override a parameter, as for run")
    md.add_argument("--out", default=None, metavar="DIR", help="folder for modes.json (default runs/CASE_modes "
                    "under the current folder); it must not hold another run's files")
    md.add_argument("--overwrite", action="store_true", help="replace the files of an earlier run in --out")
    mooring_option(md)
    sw = sub.add_parser("sweep", help="run the Cartesian grid of parameter values over a case, on a Dask cluster")
    sw.add_argument("--grid", action="append", default=[], required=True, metavar="INSTANCE.VARIABLE=V1,V2,...",
                    help="swept values of one parameter; repeatable (the grid is their Cartesian product); "
                    "a bare name (current_speed=0.257,0.386) sets it on every FMU that has it")
    sw.add_argument("--case", default=DEFAULT_CASE, help=f"base case in ssp/cases (default {DEFAULT_CASE}), "
                    "or the path of an .ssv parameter file, as for run")
    sw.add_argument("--set", action="append", default=[], metavar="INSTANCE.VARIABLE=VALUE",
                    help="a fixed override for every case; repeatable")
    sw.add_argument("--stop-time", type=_seconds, default=None, metavar="S", help="end time in s (default: the SSD's, 600)")
    sw.add_argument("--step", type=_seconds, default=None, metavar="H", help="macro step in s (default: the SSD's, 0.05)")
    sw.add_argument("--algorithm", choices=ALGORITHMS, default="gauss-seidel", help="coupling (default gauss-seidel)")
    sw.add_argument("--output-interval", type=_seconds, default=None, metavar="S",
                    help="rows in results.csv every S s (a whole number of steps)")
    sw.add_argument("--rotor", choices=list(ROTORS), default=DEFAULT_ROTOR,
                    help=f"the rotor of every case, as for run (default {DEFAULT_ROTOR})")
    mooring_option(sw, "the mooring of every case, as for run")
    start_option(sw)
    settle_option(sw)
    where = sw.add_mutually_exclusive_group()
    where.add_argument("--workers", type=_count, default=None,
                       help="worker processes of a local Dask cluster (default: one per core; 0: run here, serially)")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="run on an existing Dask cluster, e.g. tcp://10.0.0.5:8786")
    sw.add_argument("--out", required=True, metavar="DIR",
                    help="sweep folder: sweep.csv, comparison plots, one folder per case")
    sw.add_argument("--no-case-plots", action="store_true", help="skip each case's own trajectory/cable plots")
    sw.add_argument("--rerun", action="store_true", help="run every case, even those already done in --out")
    sw.add_argument("--overwrite", action="store_true",
                    help="first remove the sweep already in --out (sweep.csv, sweep.json, plots, case folders); "
                         "needed when --out holds another grid or other settings")
    sw.add_argument("--dashboard", default=None, metavar="ADDRESS",
                    help="serve the local cluster's Dask dashboard at ADDRESS, e.g. :8787 (default: none)")
    build = sub.add_parser("build", help="build the FMUs and the SSP (python build_fmu.py in a checkout)")
    build.add_argument("--out", default=None, metavar="DIR",
                       help="folder for fmu/*.fmu and UMPSystem.ssp (default: the user cache, "
                            "$UMPCOSIM_CACHE_DIR or ~/.cache/umpcosim)")
    what = build.add_mutually_exclusive_group()
    what.add_argument("--ssp-only", action="store_true",
                      help="only regenerate ssp/SystemStructure.ssd, ssp/parameters/*.ssv and docs/fmus/*.md "
                           "from the declarations (in a checkout)")
    what.add_argument("--cross-check", default=None, metavar="DIR",
                      help="also write the FMI Cross-Check layout of the FMUs under DIR: "
                           "fmus/2.0/cs/PLATFORM/umpcosim/VERSION/MODEL/ with MODEL.fmu, MODEL_in.csv, "
                           "MODEL_ref.csv (fmpy's run), MODEL_ref.opt and ReadMe.md")
    ex = sub.add_parser("export-moordyn", help="write a case's mooring lines as a MoorDyn v2 input file "
                        "(docs/mooring.md)")
    ex.add_argument("--case", default=DEFAULT_CASE, help=f"named case in ssp/cases (default {DEFAULT_CASE}), "
                    "or the path of an .ssv parameter file")
    ex.add_argument("--set", action="append", default=[], metavar="INSTANCE.VARIABLE=VALUE",
                    help="override a parameter (repeatable)")
    ex.add_argument("--rotor", choices=list(ROTORS), default=DEFAULT_ROTOR, help="the rotor (its system description)")
    mooring_option(ex, "the lines to write")
    ex.add_argument("--out", required=True, metavar="FILE", help="the MoorDyn input file to write "
                    "(with a current, current_profile.txt is written beside it)")
    ex.add_argument("--overwrite", action="store_true", help="replace FILE if it exists")
    im = sub.add_parser("import-moordyn", help="read a MoorDyn v2 input file into a layout folder that "
                        "`umpcosim run --mooring DIR` runs (docs/mooring.md)")
    im.add_argument("file", metavar="FILE", help="a MoorDyn v2 input file (current_profile.txt beside it for a current)")
    im.add_argument("--out", required=True, metavar="DIR", help="the layout folder: DIR/SystemStructure.ssd and "
                    "DIR/parameters/*.ssv (with --name: the folder for NAME.ssv)")
    im.add_argument("--name", default=None, metavar="NAME", help="instead of a layout, write a file of one line as "
                    "the case file DIR/NAME.ssv of the default system (`umpcosim run --case DIR/NAME.ssv`)")
    im.add_argument("--overwrite", action="store_true", help="replace the files written before")
    check = sub.add_parser("check-fmu", help="tell whether this machine can run an FMU, in a Python host and in "
                           "others, and why not (docs/hosts.md)")
    check.add_argument("fmu", nargs="+", metavar="FMU", help="an FMU file built by umpcosim")
    sub.metavar = "{" + ",".join(sub.choices) + "}"      # every command, in the order of the help
    return ap


def _check_fmu(args) -> int:
    """Exit status 0 if every FMU runs in both kinds of host here, else 1 (2: not an FMU of ours)."""
    from .guard import CheckError, check_fmu
    status = 0
    for path in args.fmu:
        try:
            ok, lines = check_fmu(Path(path))
        except CheckError as e:
            raise SimulationError(str(e)) from None      # exit status 2
        _say("\n".join(lines))
        status = status or (0 if ok else 1)
    return status


def _say(text: str, err: bool = False) -> None:
    """print, and keep going if the reader has gone (`umpcosim run | head -1`)."""
    stream = sys.stderr if err else sys.stdout
    try:
        print(text, file=stream, flush=True)
    except BrokenPipeError:
        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), stream.fileno())
        except (OSError, ValueError):
            pass
    except (OSError, ValueError):
        pass


def _build(args) -> int:
    from .build import SCRIPTS, BuildError, build, cached_build_dir, cross_check, regenerate_sources
    try:
        if args.ssp_only:
            for p in regenerate_sources():
                _say(f"wrote {p}")
            return 0
        if args.out is not None and not args.out.strip():
            raise SimulationError(f"--out {args.out!r}: an empty folder name")
        out = Path(args.out) if args.out else cached_build_dir()
        if out.exists() and not out.is_dir():
            raise SimulationError(f"--out {out}: is a file, not a folder")
        if args.cross_check is not None:
            if not args.cross_check.strip():
                raise SimulationError(f"--cross-check {args.cross_check!r}: an empty folder name")
            if Path(args.cross_check).exists() and not Path(args.cross_check).is_dir():
                raise SimulationError(f"--cross-check {args.cross_check}: is a file, not a folder")
        made = build(out, quiet=True)
        for p in made.values():
            _say(f"built {p}")
        if args.cross_check is not None:
            for p in cross_check(Path(args.cross_check), {m: made[m] for m in SCRIPTS}).values():
                _say(f"wrote {p}")
    except BuildError as e:
        raise SimulationError(str(e)) from None
    except OSError as e:
        raise SimulationError(f"--out {args.out or cached_build_dir()}: cannot build there "
                              f"({e.strerror or e})") from None
    return 0


def _failure_text(e: SimulationError) -> str:
    """One line: what went wrong, and where the results so far are."""
    if isinstance(e, Interrupted):
        where = f"; results so far in {e.out}/" if e.out is not None else ""
        return f"umpcosim: {e}{where}"
    upto = ""
    if isinstance(e, OutputError):       # its message says how far results.csv goes
        pass
    elif e.out is not None and e.result is not None and e.time is not None:
        upto = f"; results up to t = {e.time:g} s in {e.out}/"
    return f"umpcosim: error: {e}{upto}"


def main(argv=None) -> int:
    """The command line; returns the exit status (see `umpcosim --help`) and never raises for
    a user's input: every error is one line on stderr."""
    args = parser().parse_args(argv)
    try:
        if args.command == "build":
            return _build(args)
        if args.command == "check-fmu":
            return _check_fmu(args)
        if args.command == "export-moordyn":
            from .moordyn_file import export
            for path in export(args.case, args.set, args.rotor, args.out, args.overwrite, mooring=args.mooring):
                _say(f"wrote {path}")
            return 0
        if args.command == "import-moordyn":
            from .moordyn_file import import_moordyn
            done, note = import_moordyn(args.file, args.out, args.name, args.overwrite)
            _say(done)
            _say(f"umpcosim: note: {note}", err=True)
            return 0
        if args.command == "reference":
            from .runner import run_reference
            summary = run_reference(args.case, args.set, args.stop_time, args.step, args.out,
                                    plots=not args.no_plots, rtol=args.rtol, overwrite=args.overwrite,
                                    start=args.start, rotor=args.rotor, mooring=args.mooring,
                                    space_check=not args.no_space_check,
                                    notify=lambda text: _say(f"umpcosim: {text}", err=True))
            _say(_fmt_summary(summary))
            return 0
        if args.command == "modes":
            from .runner import run_modes
            _say("\n".join(run_modes(args.case, args.set, args.out, args.overwrite, mooring=args.mooring)[1]))
            return 0
        if args.command == "sweep":
            return _sweep(args)
        if args.resume:
            from .runner import resume
            summary = resume(args.resume, plots=not args.no_plots)
            return _finished(summary)
        from .runner import DEFAULT_MOORING, DEFAULT_ROTOR, run_case, system_folder
        summary = run_case(checkpoint_every=args.checkpoint_every,
                           case=args.case, sets=args.set, stop_time=args.stop_time, step=args.step,
                           algorithm=args.algorithm, out=args.out, output_interval=args.output_interval,
                           plots=not args.no_plots, overwrite=args.overwrite, start=args.start,
                           settle=args.settle, system_path=None if (args.rotor, args.mooring) == (DEFAULT_ROTOR, DEFAULT_MOORING)
                           else system_folder(args.rotor, args.mooring),
                           space_check=not args.no_space_check, notify=lambda text: _say(f"umpcosim: {text}", err=True))
        return _finished(summary)
    except SimulationError as e:
        for line in _warning_lines(e.warnings):
            _say(line, err=True)
        _say(_failure_text(e), err=True)
        return e.exit_status
    except SSPError as e:
        _say(f"umpcosim: error: {e}", err=True)
        return 2


def _internal_error(e: BaseException) -> int:
    """An unexpected exception: one line, and the traceback in a file to report."""
    import tempfile
    import traceback
    text = "".join(traceback.format_exception(type(e), e, e.__traceback__))
    where = None
    for folder in (None, tempfile.gettempdir()):
        try:
            from .paths import cache_dir
            base = Path(folder) if folder else cache_dir()
            base.mkdir(parents=True, exist_ok=True)
            where = base / "last_error.txt"
            where.write_text(text)
            break
        except OSError:
            where = None
    detail = f"; the traceback is in {where}" if where else ""
    _say(f"umpcosim: internal error: {type(e).__name__}: {e}{detail} (please report it)", err=True)
    return 1


def _open_standard_streams() -> None:
    """A standard stream closed by the caller (`umpcosim run >&-`, `2>&-`) is not an error: its
    descriptor is opened on the null device, so that what is said there goes nowhere (and no file
    the run opens takes descriptor 1 or 2 and receives it), and Python's stream is one again."""
    for fd, name, mode in ((0, "stdin", os.O_RDONLY), (1, "stdout", os.O_WRONLY), (2, "stderr", os.O_WRONLY)):
        try:
            os.fstat(fd)
            continue
        except OSError:
            pass
        try:
            null = os.open(os.devnull, mode)
            if null != fd:
                os.dup2(null, fd)
                os.close(null)
            if getattr(sys, name) is None:
                setattr(sys, name, open(fd, "r" if fd == 0 else "w", closefd=False))
        except OSError:
            pass


def entry(argv=None) -> None:
    """The `umpcosim` console script: main() with Ctrl-C between steps (umpcosim.interrupt),
    then exit_process (see umpcosim.fmu.exit_process). No traceback reaches the terminal."""
    from . import interrupt
    from .fmu import exit_process
    _open_standard_streams()
    interrupt.install()
    try:
        code = main(argv)
    except KeyboardInterrupt:            # a signal outside a run's steps (umpcosim.interrupt)
        _say(f"umpcosim: {interrupt.what()}", err=True)
        code = interrupt.exit_status()
    except SystemExit as e:              # argparse: --help, --version, usage errors
        code = e.code if isinstance(e.code, int) else (0 if e.code is None else 2)
    except MemoryError:
        _say("umpcosim: error: out of memory", err=True)
        code = 1
    except Exception as e:  # noqa: BLE001 - a bug: one line, the traceback in a file
        code = _internal_error(e)
    exit_process(code)


if __name__ == "__main__":
    entry()
