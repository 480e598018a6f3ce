"""The study commands of the command line: ``montecarlo``, ``sweep``, ``plot-study`` and
``export`` (the rest is in `planetmodes.cli`).

Output: a short text report (default), or with ``--format csv|json`` one table of the
result on stdout (``--table`` picks it; see `MonteCarloResult.TABLES` and
`SweepResult.TABLES`), the status lines then going to stderr so that stdout stays a
clean table. Mode numbers and sweep points in every table count from 1.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from .export import DIGITS
from .schema import field_unit, short_label

__all__ = ["add_study_parsers", "print_records"]


def _cli():
    from . import cli

    return cli


def add_study_parsers(sub, common) -> None:
    """The montecarlo, sweep, plot-study and export sub-commands."""
    cli = _cli()
    formats = ("table", "csv", "json")

    def output_args(p, tables):
        p.add_argument("--format", choices=formats, default="table",
                       help="table: a text report (default); csv or json: one table of the result "
                       "on stdout (see --table), status lines on stderr")
        p.add_argument("--table", choices=tables, default=None,
                       help=f"which table csv/json write (default: {tables[0]})")
        p.add_argument("--digits", type=cli._positive_int, default=DIGITS, metavar="N",
                       help=f"significant digits of the numbers in text tables (default {DIGITS})")

    p = sub.add_parser("montecarlo", parents=[common], help="run the config's [montecarlo] study",
                       description="Run the Monte Carlo study described by the config's "
                       "[montecarlo] table and save the result (.npz; with --out NAME.zarr a "
                       "chunked store written as the study runs, resumed by running the same "
                       "command again). `planetmodes example` "
                       "writes a config with a [montecarlo] table to start from.")
    cli._add_config_args(p)
    p.add_argument("--samples", type=cli._positive_int, metavar="N",
                   help="number of samples (default: the config's)")
    p.add_argument("--seed", type=cli._nonneg_int, metavar="S",
                   help="random seed (default: the config's)")
    p.add_argument("--modes", type=cli._positive_int, metavar="K",
                   help="classify and track the K lowest modes only (a degenerate group closed; every "
                   "mode's frequency is still solved): faster for K well below the mode count "
                   "(default: the config's modes, else every mode)")
    p.add_argument("--max-frequency-hz", type=cli._positive_float, metavar="F",
                   help="instead of --modes: the nominal gear's modes up to F Hz (default: the config's)")
    cli._add_study_args(p)
    _add_speed_args(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    output_args(p, ("summary", "splitting", "samples", "parameters"))
    p.set_defaults(func=cmd_montecarlo)

    p = sub.add_parser("sweep", parents=[common], help="sweep one parameter (or tied parameters)",
                       description="Track the modes while one parameter (or several tied "
                       "parameters, 'a + b') runs over a range and save the result (.npz; with --out "
                       "NAME.zarr a store written as the sweep runs, resumed by running the same "
                       "sweep again). Without --path the config's [sweep] table is used.")
    cli._add_config_args(p)
    p.add_argument("--path", metavar="PATH",
                   help="parameter path, e.g. ring_mesh.stiffness, sun.bearings[*].radial, "
                   "'sun_mesh.stiffness + ring_mesh.stiffness' (default: the config's [sweep])")
    p.add_argument("--values", nargs=3, metavar=("START", "STOP", "COUNT"),
                   help="COUNT values from START to STOP (inclusive); numbers in the path's unit "
                   "or quantities such as '5 kN/um'")
    p.add_argument("--log", action="store_true", help="logarithmic spacing of the values")
    p.add_argument("--relative", action="store_true",
                   help="START and STOP are factors of the nominal values (ties of different units)")
    cli._add_study_args(p)
    _add_speed_args(p)
    output_args(p, ("points", "veering"))
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("plot-study", parents=[common], help="plot a saved study (.npz)",
                       description="Plot a Monte Carlo or sweep result saved by the "
                       "montecarlo/sweep commands (the kind is read from the file).")
    p.add_argument("study", metavar="STUDY", help="result file (.npz)")
    p.add_argument("-o", "--output", required=True, metavar="FILE",
                   help="output file (.png, .svg or .pdf)")
    p.add_argument("--kind", choices=("auto", "distributions", "splitting", "correlation", "sweep"),
                   default="auto", help="which picture (default: distributions for a Monte "
                   "Carlo result, sweep for a sweep)")
    p.add_argument("--max-hz", type=cli._positive_float, metavar="F",
                   help="sweep plot: only modes up to F Hz")
    p.add_argument("--dpi", type=cli._dpi(), default=150)
    p.set_defaults(func=cmd_plot_study)

    p = sub.add_parser("export", parents=[common], help="write a table of a saved study as CSV or JSON",
                       description="Write one table of a saved Monte Carlo or sweep result "
                       "(.npz) as CSV or JSON: Monte Carlo summary, splitting, samples (long form) "
                       "or parameters; sweep points (long form) or veering.")
    p.add_argument("study", metavar="STUDY", help="result file (.npz)")
    p.add_argument("--table", metavar="TABLE", default=None,
                   help="Monte Carlo: summary (default), splitting, samples, parameters; "
                   "sweep: points (default), veering")
    p.add_argument("--format", choices=("csv", "json"), default="csv", help="default: csv")
    p.add_argument("-o", "--output", metavar="FILE", help="output file (default: stdout)")
    p.set_defaults(func=cmd_export)


def _add_speed_args(p) -> None:
    """--speed-rpm, --fixed, --input (the flags of `cli_speed`): the study at speed."""
    from .cli_speed import _add_member_args

    p.add_argument("--speed-rpm", type=float, metavar="RPM", help="solve every sample at speed: the "
                   "input member's speed (rev/min, signed; members from --fixed/--input or the config's "
                   "[operating] table); a sweep can also sweep --path operating.speed_rpm")
    _add_member_args(p)


def _study_operating(args, gear, table):
    """The operating point of a study from the flags (when any is given), else the study
    table's `operating` value (`table`: None, True or a table), else None."""
    import planetmodes as pm
    from .cli_speed import _members

    if args.speed_rpm is None and args.fixed is None and args.input is None:
        return table
    fixed, inp, speed = _members(args, gear)
    return pm.OperatingPoint(fixed, inp, 0.0 if speed is None else speed)


# ---- printing --------------------------------------------------------------------------------
def print_records(records: list, out=None, digits: int = DIGITS) -> None:
    """A compact fixed-width table of a list of dicts, numbers to `digits` significant
    digits (study statistics: a spread of 0.4 Hz keeps its digits)."""
    out = out or sys.stdout
    if not records:
        print("(empty)", file=out)
        return
    keys = list(dict.fromkeys(k for r in records for k in r))

    def cell(v, key=""):
        if isinstance(v, bool) or v is None:
            return str(v)
        if isinstance(v, float) or (hasattr(v, "dtype") and getattr(v, "ndim", 1) == 0):
            try:
                x = float(v)
            except (TypeError, ValueError):
                return str(v)
            return f"{x:.{digits}g}"
        if isinstance(v, (list, tuple)):
            return ",".join(cell(x, key) for x in v)
        return str(v)

    table = [[cell(r.get(k, ""), k) for k in keys] for r in records]
    widths = [max(len(k), *(len(row[j]) for row in table)) for j, k in enumerate(keys)]
    print("  ".join(k.rjust(w) for k, w in zip(keys, widths)), file=out)
    for row in table:
        print("  ".join(c.rjust(w) for c, w in zip(row, widths)), file=out)


_SUMMARY_COLUMNS = ("mode", "type", "multiplicity", "nominal_hz", "mean_hz", "std_hz",
                    "q05_hz", "q50_hz", "q95_hz", "purity_min", "ambiguous", "growth_max", "unstable")


def _compact_summary(rows: list) -> list:
    """Monte Carlo summary rows with the main columns and short type codes."""
    out = []
    for r in rows:
        keep = {("mult" if k == "multiplicity" else k): r[k] for k in _SUMMARY_COLUMNS if k in r}
        if "type" in keep:
            keep["type"] = short_label(keep["type"])
        out.append(keep)
    return out


def _write_table(res, args) -> None:
    """The --format csv/json table of a result on stdout."""
    text = res.to_csv(table=args.table) if args.format == "csv" else res.to_json(table=args.table)
    sys.stdout.write(text)


# ---- commands --------------------------------------------------------------------------------
def cmd_montecarlo(args) -> int:
    cli = _cli()
    # a .zarr output is a chunked store written as the study runs (rerun to resume)
    store = args.out.endswith(".zarr")
    out = Path(args.out) if store else cli._output_path(args.out)
    if store and not out.parent.is_dir():
        raise cli.InputError(f"{args.out}: directory {str(out.parent)!r} does not exist")
    cfg, name = cli._load_config(args)
    import planetmodes as pm

    study = pm.MonteCarlo.from_config(cfg, samples=args.samples, seed=args.seed, rtol=args.rtol,
                                      modes=args.modes, max_frequency_hz=args.max_frequency_hz)
    op = _study_operating(args, study.gear, study.speed.operating if study.speed else None)
    if op is not None and (study.speed is None or op != study.speed.operating):
        keep = {} if study.speed is None else {"torque": study.speed.torque, "outputs": list(study.speed.outputs)}
        if study.max_frequency_hz is not None:   # refused at speed, naming it
            keep["max_frequency_hz"] = study.max_frequency_hz
        elif study.modes is not None:
            keep["modes"] = study.modes
        study = pm.MonteCarlo(study.gear, study.perturbations, study.samples, study.seed, study.chunk_size,
                              study.rtol, operating=op, **keep)
    res = study.run(threads=args.threads, progress=cli._show_progress(args), store=out if store else None)
    if store:
        if args.format != "table" and (args.table or "summary") not in res.TABLES:
            res = res.load()   # the long tables need the samples in memory
    else:
        out = res.save(out)
    info = sys.stdout if args.format == "table" else sys.stderr
    rejected = dict(res.rejected or {})
    print(f"{name}: Monte Carlo, {res.accepted} of {res.samples} samples accepted "
          f"(seed {res.seed}); rejected: "
          + (", ".join(f"{k} {v}" for k, v in rejected.items()) if rejected else "none"), file=info)
    if args.format != "table":
        _write_table(res, args)
        print(f"wrote {out}", file=info)
        return 0
    print("parameters: " + ", ".join(res.parameter_names))
    if getattr(res, "modes", None) is not None:
        fmax = f", the nominal modes up to {res.max_frequency_hz:g} Hz" if res.max_frequency_hz is not None else ""
        print(f"tracked: the {res.tracked_modes} lowest of {len(res.nominal_frequencies_hz)} modes "
              f"(modes {res.modes}{fmax}; every frequency solved)")
    if getattr(res, "operating", None):
        op = res.operating
        print(f"at speed: {op['input']} {op['speed_rpm']:g} rpm, {op['fixed']} held (frequencies in the "
              "carrier frame; growth_max 1/s, unstable: fraction of samples)")
    print_records(_compact_summary(res.summary()), digits=args.digits)
    if getattr(res, "load_sharing", None) is not None:
        print(f"load-sharing factor (torque {res.torque:g} N m):")
        print_records([res.load_sharing_summary()], digits=args.digits)
    splitting = res.pair_splitting()
    if splitting:
        print("splitting of degenerate groups, (max - min) / nominal:")
        print_records([{"modes": r["modes"], "type": short_label(r["type"]),
                        "nominal_hz": r["nominal_hz"],
                        **{k: r[k] for k in ("mean", "q50", "q95", "max") if k in r}}
                       for r in splitting], digits=args.digits)
    print(f"wrote {out}")
    return 0


def _value(text: str, path: str, relative: bool, what: str) -> float:
    """A --values START/STOP: a number, or a quantity string in the path's unit."""
    cli = _cli()
    try:
        return float(text)
    except ValueError:
        pass
    unit = field_unit(path.split("+")[0].strip())
    if relative or not unit or not text.strip()[:1].isdigit() and not text.strip()[:2].lstrip("+-.")[:1].isdigit():
        raise cli.InputError("--values: START and STOP must be numbers"
                             + ("" if relative or not unit else " or quantities such as '5 kN/um'")
                             + f", got {text!r} for {what}")
    from .units import to_si

    return float(to_si(text, unit, f"--values {what}"))


def _sweep_values(args):
    import numpy as np

    cli = _cli()
    start_s, stop_s, count_s = args.values
    start = _value(start_s, args.path, args.relative, "START")
    stop = _value(stop_s, args.path, args.relative, "STOP")
    try:
        count = int(count_s)
    except ValueError:
        raise cli.InputError(f"--values: COUNT must be an integer, got {count_s!r}") from None
    if count < 2:
        raise cli.InputError(f"--values: COUNT must be >= 2, got {count}")
    from .schema import MAX_SWEEP_POINTS

    if count > MAX_SWEEP_POINTS:
        raise cli.InputError(f"--values: COUNT must be <= {MAX_SWEEP_POINTS}, got {count}")
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise cli.InputError(f"--values: START and STOP must be finite, got {start_s} {stop_s}")
    if args.log:
        if start <= 0 or stop <= 0:
            raise cli.InputError(f"--values: START and STOP must be > 0 with --log, got {start_s} {stop_s}")
        return np.geomspace(start, stop, count)
    return np.linspace(start, stop, count)


def cmd_sweep(args) -> int:
    cli = _cli()
    # a .zarr output is a store written as the sweep runs (rerun to resume)
    in_store = args.out.endswith(".zarr")
    out = Path(args.out) if in_store else cli._output_path(args.out)
    if in_store and not out.parent.is_dir():
        raise cli.InputError(f"{args.out}: directory {str(out.parent)!r} does not exist")
    cfg, name = cli._load_config(args)
    import planetmodes as pm
    from .gear import PlanetaryGear
    from .schema import BATCH_RTOL
    from .studies.sweep import sweep_spec

    if args.path is not None:
        if args.values is None:
            raise cli.InputError("--values: give START STOP COUNT with --path")
        path, values, relative, log = args.path, _sweep_values(args), args.relative, args.log
        rtol, table_op = BATCH_RTOL, None
    elif args.values is not None:
        raise cli.InputError("--path: give the parameter path of --values")
    elif "sweep" in cfg:
        spec = sweep_spec(cfg["sweep"])
        path, values, relative, log = spec["path"], spec["values"], spec["relative"], spec["log"]
        rtol, table_op = spec["rtol"], spec["operating"]
    else:
        raise cli.InputError("--path: give --path and --values, or a [sweep] table in the config "
                             "(`planetmodes example eritenel-parker-2009` writes one)")
    gear = PlanetaryGear.from_dict({k: v for k, v in cfg.items() if k not in ("montecarlo", "sweep")})
    from .studies.speed import SPEED_PATH, operating_arg

    op = _study_operating(args, gear, table_op)
    if op is None and path == SPEED_PATH:
        op = _study_operating(argparse.Namespace(**{**vars(args), "speed_rpm": 0.0}), gear, None)
    if op is not None:
        op = operating_arg(op, gear, "sweep.operating")
    res = pm.sweep(gear, path, values, threads=args.threads, relative=relative,
                   rtol=rtol if args.rtol is None else args.rtol, operating=op, store=out if in_store else None)
    out = out if in_store else res.save(out)
    info = sys.stdout if args.format == "table" else sys.stderr
    what = "factors of the nominal values" if relative else "values"
    print(f"{name}: swept {res.paths[0]} over {len(values)} {what} from {values[0]:g} to {values[-1]:g}"
          + (" (log spacing)" if log else ""), file=info)
    if args.format != "table":
        _write_table(res, args)
        print(f"wrote {out}", file=info)
        return 0
    events = list(res.veering or [])
    if events:
        print(f"{len(events)} veering/crossing event(s) between neighbouring tracked modes "
              "(modes and points from 1):")
        print_records(events, digits=args.digits)
    else:
        print("no veering or crossing found")
    print(f"wrote {out}")
    return 0


def _study_kind(path: Path) -> str:
    """"montecarlo" or "sweep": the kind recorded in a saved result (ConfigError otherwise)."""
    from .studies import store
    from .studies.studyfile import read

    if store.is_store(path):
        from .studies.store import ATTR, location, _zarr

        try:
            meta = dict(_zarr().open_group(store=location(path), mode="r").attrs).get(ATTR)
        except Exception:
            meta = None
        return meta.get("kind") if isinstance(meta, dict) and meta.get("kind") in ("montecarlo", "sweep") \
            else "montecarlo"   # anything else: the Monte Carlo reader names the problem
    return read(path, arrays=False)[0]


def _stored(res) -> bool:
    """Whether a study result is read lazily from a store."""
    from .studies.stored import StoredMonteCarloResult

    return isinstance(res, StoredMonteCarloResult)


def _load_study(text: str):
    cli = _cli()
    path = Path(text)
    if not path.exists():
        raise cli.InputError(f"{text}: no such file")
    kind = _study_kind(path)
    import planetmodes as pm

    from .studies import store

    if store.is_store(path) and kind == "montecarlo":   # read lazily: summaries chunk by chunk
        return kind, pm.MonteCarloResult.open(path)
    cls = pm.MonteCarloResult if kind == "montecarlo" else pm.SweepResult
    return kind, cls.load(path)


def cmd_plot_study(args) -> int:
    cli = _cli()
    if not Path(args.study).exists():
        raise cli.InputError(f"{args.study}: no such file")
    figure_path = cli._figure_path(args.output)
    kind, res = _load_study(args.study)
    if _stored(res):   # a store: the plots draw an evenly spread subset
        res = res.plot_sample()
    cli._use_agg()
    from . import plotting

    if kind == "montecarlo":
        which = "distributions" if args.kind == "auto" else args.kind
        if which == "sweep":
            raise cli.InputError(f"--kind sweep: {args.study} is a Monte Carlo result")
        fig = {"distributions": plotting.plot_study_distributions,
               "splitting": plotting.plot_pair_splitting,
               "correlation": plotting.plot_correlation}[which](res)
    else:
        if args.kind not in ("auto", "sweep"):
            raise cli.InputError(f"--kind {args.kind}: {args.study} is a sweep result")
        fig = plotting.plot_sweep(res, max_hz=args.max_hz)
    cli._save(fig, figure_path, args.dpi)
    print(f"wrote {figure_path}")
    return 0


def cmd_export(args) -> int:
    cli = _cli()
    _kind, res = _load_study(args.study)
    if _stored(res) and args.table not in (None, *res.TABLES):
        res = res.load()   # a store: its long tables need the samples in memory
    if args.table is not None and args.table not in res.TABLES:
        raise cli.InputError(f"--table: {args.study} has the tables {', '.join(res.TABLES)}, "
                             f"got {args.table!r}")
    path = cli._output_path(args.output) if args.output else None
    text = res.to_csv(table=args.table) if args.format == "csv" else res.to_json(table=args.table)
    if path is None:
        sys.stdout.write(text)
    else:
        path.write_text(text, encoding="utf-8")
        print(f"wrote {path}", file=sys.stderr)
    return 0
