"""The ``planetmodes`` command line (also ``python -m planetmodes``).

Commands::

    planetmodes example eritenel-parker-2009 [--planets 5] > gear.toml
    planetmodes modes CONFIG [--format table|json|csv] [--count N] [--method auto|full|structured]
    planetmodes plot-mode CONFIG --mode 8 -o mode8.png      (.png, .svg, .pdf, or .gif: animation)
    planetmodes plot-spectrum CONFIG -o spectrum.png [--max-hz F]
    planetmodes report CONFIG -o report.html [--max-modes N] [--max-hz F]
    planetmodes montecarlo CONFIG --out study.npz [--samples N] [--seed S] [--threads T] [--quiet]
    planetmodes sweep CONFIG --path ring_mesh.stiffness --values START STOP COUNT [--log] --out sweep.npz
                      [--threads T]
    planetmodes plot-study study.npz -o study.png [--kind distributions|splitting|correlation|sweep]

CONFIG is a TOML file, or ``--example NAME [--planets N]`` for a built-in gear.
Errors in the input (invalid config, missing file, unstable gear) print one line,
``planetmodes: error: <message>``, and exit with status 2; ``--debug`` adds the
traceback.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
import sys
import traceback
from pathlib import Path

from .schema import short_label

__all__ = ["main", "build_parser"]

PROG = "planetmodes"
_FIGURE_SUFFIXES = (".png", ".svg", ".pdf")


class InputError(Exception):
    """A problem with the user's input that is not a ConfigError (exit status 2)."""


class _Parser(argparse.ArgumentParser):
    """argparse with the same one-line error format as the rest of the CLI (exit 2)."""

    def error(self, message):  # noqa: D102 - argparse API
        self.print_usage(sys.stderr)
        self.exit(2, f"{PROG}: error: {message}\n")


# ---- argument helpers ------------------------------------------------------------------------
def _int_at_least(low: int):
    """An argparse type: an integer >= low."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"must be >= {low}, got {value}")
        return value

    return parse


_positive_int = _int_at_least(1)
_nonneg_int = _int_at_least(0)


def _int_in(low: int, high: int):
    """An argparse type: an integer in [low, high] (`schema` limits)."""
    at_least = _int_at_least(low)

    def parse(text: str) -> int:
        value = at_least(text)
        if value > high:
            raise argparse.ArgumentTypeError(f"must be <= {high}, got {value}")
        return value

    return parse


def _dpi():
    from .schema import MAX_DPI

    return _int_in(1, MAX_DPI)


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
    return value


def _max_frames() -> int:
    from .schema import MAX_FRAMES

    return MAX_FRAMES


def _example_names() -> list[str]:
    from .examples import EXAMPLES

    return sorted(EXAMPLES)


def _add_study_args(p: argparse.ArgumentParser) -> None:
    """The result file and worker threads of a study command (montecarlo, sweep)."""
    p.add_argument("--out", required=True, metavar="FILE", help="result file (.npz)")
    p.add_argument("--threads", type=_positive_int, metavar="T",
                   help="worker threads (default: all cores)")


def _add_config_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("config", nargs="?", metavar="CONFIG",
                   help="gear config, a TOML file (or use --example)")
    p.add_argument("--example", choices=_example_names(), metavar="NAME",
                   help=f"a built-in gear instead of CONFIG: {', '.join(_example_names())}")
    p.add_argument("--planets", type=_positive_int, metavar="N",
                   help="number of planets of the --example gear (default: the example's own)")


def build_parser() -> argparse.ArgumentParser:
    """The argparse parser of the ``planetmodes`` command."""
    from . import __version__

    # --debug is accepted before and after the command; the copy on the sub-commands
    # uses SUPPRESS so that it does not overwrite a --debug given before the command.
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                        help="show the full traceback on errors")

    parser = _Parser(prog=PROG, description="Vibration modes of helical planetary gears "
                     "(Eritenel & Parker 2009 model).")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    parser.add_argument("--debug", action="store_true", default=False,
                        help="show the full traceback on errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    p = sub.add_parser("example", parents=[common], help="print a commented example config (TOML)",
                       description="Print a complete, commented TOML config of a built-in gear; "
                       "redirect it into a file to start your own.")
    p.add_argument("name", choices=_example_names(), metavar="NAME",
                   help=f"example name: {', '.join(_example_names())}")
    p.add_argument("--planets", type=_positive_int, metavar="N",
                   help="number of (equally spaced) planets (default: the example's own)")
    p.set_defaults(func=cmd_example)

    p = sub.add_parser("modes", parents=[common], help="print the mode table",
                       description="Natural frequencies and mode types, in the layout of "
                       "Table 2 of Eritenel & Parker (2009).")
    _add_config_args(p)
    p.add_argument("--format", choices=("table", "json", "csv"), default="table",
                   help="output format (default: table)")
    p.add_argument("--count", type=_nonneg_int, metavar="N",
                   help="only the lowest N modes (default: all)")
    p.add_argument("--method", choices=("auto", "full", "structured"), default="auto",
                   help="solver (default: auto = structured for tuned gears, else full)")
    p.set_defaults(func=cmd_modes)

    p = sub.add_parser("plot-mode", parents=[common], help="draw a mode shape",
                       description="Draw the shape of one mode (front and side view); a "
                       "degenerate group is drawn with its whole canonical basis. The output "
                       "format follows the suffix: .png, .svg, .pdf, or .gif (animation).")
    _add_config_args(p)
    p.add_argument("--mode", type=_positive_int, default=1, metavar="K",
                   help="mode number, 1-based as in the mode table (default: 1)")
    p.add_argument("-o", "--output", required=True, metavar="FILE",
                   help="output file (.png, .svg, .pdf or .gif)")
    p.add_argument("--dpi", type=_dpi(), default=150, help="resolution of PNG/GIF output")
    p.add_argument("--frames", type=_int_in(1, _max_frames()), default=24,
                   help="frames of a .gif animation (default: 24)")
    p.add_argument("--method", choices=("auto", "full", "structured"), default="auto")
    p.set_defaults(func=cmd_plot_mode)

    p = sub.add_parser("plot-spectrum", parents=[common], help="draw the natural frequencies",
                       description="Draw the natural frequencies as stems coloured by mode type.")
    _add_config_args(p)
    p.add_argument("-o", "--output", required=True, metavar="FILE",
                   help="output file (.png, .svg or .pdf)")
    p.add_argument("--max-hz", type=_positive_float, metavar="F",
                   help="only frequencies up to F Hz")
    p.add_argument("--dpi", type=_dpi(), default=150)
    p.add_argument("--method", choices=("auto", "full", "structured"), default="auto")
    p.set_defaults(func=cmd_plot_spectrum)

    p = sub.add_parser("report", parents=[common], help="write a self-contained HTML report",
                       description="One HTML file (no network needed) with the config, the "
                       "mode table, the spectrum and the mode shapes.")
    _add_config_args(p)
    p.add_argument("-o", "--output", required=True, metavar="FILE", help="output .html file")
    p.add_argument("--max-modes", type=_nonneg_int, default=20, metavar="N",
                   help="draw the shapes of the lowest N modes (default: 20)")
    p.add_argument("--max-hz", type=_positive_float, metavar="F",
                   help="draw only shapes up to F Hz")
    p.add_argument("--image-format", choices=("png", "svg"), default="png",
                   help="embedded pictures as base64 PNG (default) or inline SVG")
    p.add_argument("--method", choices=("auto", "full", "structured"), default="auto")
    p.set_defaults(func=cmd_report)

    p = sub.add_parser("montecarlo", parents=[common], help="run the config's [montecarlo] study",
                       description="Run the Monte Carlo study described by the config's "
                       "[montecarlo] table and save the result (.npz).")
    _add_config_args(p)
    p.add_argument("--samples", type=_positive_int, metavar="N",
                   help="number of samples (default: the config's)")
    p.add_argument("--seed", type=_nonneg_int, metavar="S",
                   help="random seed (default: the config's)")
    _add_study_args(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_montecarlo)

    p = sub.add_parser("sweep", parents=[common], help="sweep one parameter",
                       description="Track the modes while one parameter runs over a range "
                       "and save the result (.npz).")
    _add_config_args(p)
    p.add_argument("--path", required=True, metavar="PATH",
                   help="parameter path, e.g. ring_mesh.stiffness")
    p.add_argument("--values", required=True, nargs=3, metavar=("START", "STOP", "COUNT"),
                   help="COUNT values from START to STOP (inclusive)")
    p.add_argument("--log", action="store_true", help="logarithmic spacing of the values")
    _add_study_args(p)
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
    p.add_argument("--max-hz", type=_positive_float, metavar="F",
                   help="sweep plot: only modes up to F Hz")
    p.add_argument("--dpi", type=_dpi(), default=150)
    p.set_defaults(func=cmd_plot_study)
    return parser


# ---- shared steps ----------------------------------------------------------------------------
def _load_config(args) -> tuple[dict, str]:
    """(validated config dict, display name) from CONFIG or --example/--planets."""
    from .examples import EXAMPLES
    from .toml import load_toml

    if args.example and args.config:
        raise InputError("give either CONFIG or --example, not both")
    if args.example:
        fn = EXAMPLES[args.example]
        cfg = fn(args.planets) if args.planets is not None else fn()
        return cfg, cfg.get("name", args.example)
    if args.planets is not None:
        raise InputError("--planets: only with --example (a config file sets its own planets)")
    if not args.config:
        raise InputError("CONFIG: give a config file or --example NAME")
    path = Path(args.config)
    if not path.exists():
        raise InputError(f"{args.config}: no such file")
    if path.is_dir():
        raise InputError(f"{args.config}: is a directory, expected a TOML file")
    cfg = load_toml(path)
    return cfg, cfg.get("name", path.stem)


def _gear_and_modes(args):
    from .gear import PlanetaryGear

    cfg, name = _load_config(args)
    gear = PlanetaryGear.from_dict(cfg)
    modes = gear.modes(method=getattr(args, "method", "auto"))
    return cfg, name, gear, modes


def _use_agg() -> None:
    import matplotlib

    if "matplotlib.pyplot" not in sys.modules:
        matplotlib.use("Agg")


def _figure_path(text: str, allowed=_FIGURE_SUFFIXES) -> Path:
    from ._files import check_writable

    path = Path(text)
    if path.suffix.lower() not in allowed:
        raise InputError(f"{text}: unknown picture format {path.suffix or '(none)'!r}, "
                         f"use one of {', '.join(allowed)}")
    return check_writable(path, "picture file")


def _save(fig, path: Path, dpi: int) -> None:
    from .plotting.common import close_figure

    fig.savefig(path, dpi=dpi)
    close_figure(fig)


def _show_progress(args) -> bool:
    return not getattr(args, "quiet", False) and sys.stderr.isatty()


def _output_path(text: str) -> Path:
    """An output path checked before any work: its directory exists and can be written."""
    from ._files import check_writable

    return check_writable(text)


# ---- commands --------------------------------------------------------------------------------
def cmd_example(args) -> int:
    from .examples import EXAMPLES
    from .toml import dumps_toml

    fn = EXAMPLES[args.name]
    cfg = fn(args.planets) if args.planets is not None else fn()
    header = (f"planetmodes example config: {args.name}, {cfg['planets']} planets\n"
              "Units: SI (m, kg, kg m^2, N/m, N m/rad); angles in degrees.\n"
              f"Made by `{PROG} example {args.name}"
              + (f" --planets {args.planets}" if args.planets is not None else "") + "`; "
              f"try `{PROG} modes <this file>`.")
    if args.name == "eritenel-parker-2009":
        header += ("\nThe gear of Table 1 of Eritenel & Parker, J. Sound Vib. 325 (2009) 397-420,\n"
                   "with the ring mass corrected to 2.512 kg (see the model notes).")
    sys.stdout.write(dumps_toml(cfg, header_comment=header, comments=True))
    return 0


def cmd_modes(args) -> int:
    _cfg, name, gear, modes = _gear_and_modes(args)
    rows = modes.rows(args.count)
    if args.format == "json":
        doc = {"gear": name, "planets": gear.planets, "method": modes.method, "modes": rows}
        sys.stdout.write(json.dumps(doc, indent=2) + "\n")
    elif args.format == "csv":
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=["mode", "frequency_hz", "type", "multiplicity", "purity"],
                           lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({**r, "frequency_hz": repr(r["frequency_hz"]), "purity": repr(r["purity"])})
        sys.stdout.write(buf.getvalue())
    else:
        print(f"{name}: {gear.planets} planets, {gear.n_dof} DOFs, {modes.method} solver")
        print(modes.table(args.count))
    return 0


def _mode_index(modes, k: int) -> int:
    if not 1 <= k <= len(modes):
        raise InputError(f"--mode: must be between 1 and {len(modes)}, got {k}")
    return k - 1


def cmd_plot_mode(args) -> int:
    path = _figure_path(args.output, _FIGURE_SUFFIXES + (".gif",))
    _cfg, _name, _gear, modes = _gear_and_modes(args)
    index = _mode_index(modes, args.mode)
    _use_agg()
    from . import plotting

    if path.suffix.lower() == ".gif":
        plotting.animate_mode(modes, index, path, frames=max(2, args.frames),
                              dpi=min(args.dpi, 120))
    else:
        _save(plotting.plot_mode(modes, index), path, args.dpi)
    print(f"wrote {path}")
    return 0


def cmd_plot_spectrum(args) -> int:
    path = _figure_path(args.output)
    _cfg, _name, _gear, modes = _gear_and_modes(args)
    _use_agg()
    from . import plotting

    _save(plotting.plot_spectrum(modes, max_hz=args.max_hz), path, args.dpi)
    print(f"wrote {path}")
    return 0


def cmd_report(args) -> int:
    path = _output_path(args.output)
    cfg, name, _gear, modes = _gear_and_modes(args)
    _use_agg()
    from .report import write_report

    write_report(modes, path, config=cfg, title=name, max_modes=args.max_modes,
                 max_hz=args.max_hz, image_format=args.image_format)
    print(f"wrote {path}")
    return 0


def _print_records(records: list, out=None) -> None:
    """A compact fixed-width table of a list of dicts (numbers to 6 significant digits)."""
    out = out or sys.stdout
    if not records:
        print("(empty)", file=out)
        return
    keys = list(dict.fromkeys(k for r in records for k in r))

    def cell(v):
        if isinstance(v, bool) or v is None:
            return str(v)
        if isinstance(v, float) or (hasattr(v, "dtype") and getattr(v, "ndim", 1) == 0):
            try:
                return f"{float(v):.6g}"
            except (TypeError, ValueError):
                return str(v)
        if isinstance(v, (list, tuple)):
            return ",".join(cell(x) for x in v)
        return str(v)

    table = [[cell(r.get(k, "")) for k in keys] for r in records]
    widths = [max(len(k), *(len(row[j]) for row in table)) for j, k in enumerate(keys)]
    print("  ".join(k.rjust(w) for k, w in zip(keys, widths)), file=out)
    for row in table:
        print("  ".join(c.rjust(w) for c, w in zip(row, widths)), file=out)


_SUMMARY_COLUMNS = ("mode", "type", "multiplicity", "nominal_hz", "mean_hz", "std_hz",
                    "q05_hz", "q50_hz", "q95_hz", "purity_min", "ambiguous")


def _compact_summary(rows: list) -> list:
    """Monte Carlo summary rows with the main columns and short type codes."""
    out = []
    for r in rows:
        keep = {("mult" if k == "multiplicity" else k): r[k] for k in _SUMMARY_COLUMNS if k in r}
        if "type" in keep:
            keep["type"] = short_label(keep["type"])
        out.append(keep)
    return out


def cmd_montecarlo(args) -> int:
    out = _output_path(args.out)
    cfg, name = _load_config(args)
    import planetmodes as pm

    study = pm.MonteCarlo.from_config(cfg, samples=args.samples, seed=args.seed)
    res = study.run(threads=args.threads, progress=_show_progress(args))
    out = res.save(out)
    rejected = dict(res.rejected or {})
    print(f"{name}: Monte Carlo, {res.accepted} of {res.samples} samples accepted "
          f"(seed {res.seed}); rejected: "
          + (", ".join(f"{k} {v}" for k, v in rejected.items()) if rejected else "none"))
    print("parameters: " + ", ".join(res.parameter_names))
    _print_records(_compact_summary(res.summary()))
    splitting = res.pair_splitting()
    if splitting:
        print("splitting of degenerate groups, (max - min) / nominal:")
        _print_records([{"modes": r["modes"], "type": short_label(r["type"]),
                         "nominal_hz": r["nominal_hz"],
                         **{k: r[k] for k in ("mean", "q50", "q95", "max") if k in r}}
                        for r in splitting])
    print(f"wrote {out}")
    return 0


def _sweep_values(args):
    import numpy as np

    start_s, stop_s, count_s = args.values
    try:
        start, stop = float(start_s), float(stop_s)
    except ValueError:
        raise InputError(f"--values: START and STOP must be numbers, got {start_s!r} {stop_s!r}") from None
    try:
        count = int(count_s)
    except ValueError:
        raise InputError(f"--values: COUNT must be an integer, got {count_s!r}") from None
    if count < 2:
        raise InputError(f"--values: COUNT must be >= 2, got {count}")
    from .schema import MAX_SWEEP_POINTS

    if count > MAX_SWEEP_POINTS:
        raise InputError(f"--values: COUNT must be <= {MAX_SWEEP_POINTS}, got {count}")
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise InputError(f"--values: START and STOP must be finite, got {start_s} {stop_s}")
    if args.log:
        if start <= 0 or stop <= 0:
            raise InputError(f"--values: START and STOP must be > 0 with --log, got {start_s} {stop_s}")
        return np.geomspace(start, stop, count)
    return np.linspace(start, stop, count)


def cmd_sweep(args) -> int:
    out = _output_path(args.out)
    values = _sweep_values(args)
    cfg, name = _load_config(args)
    import planetmodes as pm
    from .gear import PlanetaryGear

    gear = PlanetaryGear.from_dict({k: v for k, v in cfg.items() if k not in ("montecarlo", "sweep")})
    res = pm.sweep(gear, args.path, values, threads=args.threads)
    out = res.save(out)
    print(f"{name}: swept {args.path} over {len(values)} values from {values[0]:g} to {values[-1]:g}"
          + (" (log spacing)" if args.log else ""))
    events = list(res.veering or [])
    if events:
        print(f"{len(events)} veering/crossing event(s) between neighbouring tracked modes:")
        _print_records(events)
    else:
        print("no veering or crossing found")
    print(f"wrote {out}")
    return 0


def _study_kind(path: Path) -> str:
    """"montecarlo" or "sweep": the kind recorded in a saved result (ConfigError otherwise)."""
    from .studies.studyfile import read

    return read(path, arrays=False)[0]


def cmd_plot_study(args) -> int:
    path = Path(args.study)
    if not path.exists():
        raise InputError(f"{args.study}: no such file")
    figure_path = _figure_path(args.output)
    kind = _study_kind(path)
    import planetmodes as pm

    _use_agg()
    from . import plotting

    if kind == "montecarlo":
        res = pm.MonteCarloResult.load(path)
        which = "distributions" if args.kind == "auto" else args.kind
        if which == "sweep":
            raise InputError(f"--kind sweep: {args.study} is a Monte Carlo result")
        fig = {"distributions": plotting.plot_study_distributions,
               "splitting": plotting.plot_pair_splitting,
               "correlation": plotting.plot_correlation}[which](res)
    else:
        res = pm.SweepResult.load(path)
        if args.kind not in ("auto", "sweep"):
            raise InputError(f"--kind {args.kind}: {args.study} is a sweep result")
        fig = plotting.plot_sweep(res, max_hz=args.max_hz)
    _save(fig, figure_path, args.dpi)
    print(f"wrote {figure_path}")
    return 0


# ---- entry point -----------------------------------------------------------------------------
def _input_errors() -> tuple:
    from ._core import SolveError
    from .config import ConfigError

    # ConfigError and SolveError are ValueErrors; other ValueErrors raised by the library
    # are about argument values too (e.g. an unknown parameter path).
    return (ConfigError, SolveError, InputError, OSError, ValueError)


def main(argv=None) -> int:
    """Run the command line; returns the exit status (0 ok, 2 bad input, 1 other failure)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # usage errors (2), --help and --version (0): a status, not an exit
        return exc.code if isinstance(exc.code, int) else 2
    if argv is not None and not all(isinstance(a, str) for a in argv):
        print(f"{PROG}: error: arguments must be strings", file=sys.stderr)
        return 2
    debug = bool(getattr(args, "debug", False))
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        if debug:
            traceback.print_exc()
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # stdout closed early (e.g. `planetmodes modes ... | head`): not an error
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except OSError:
            pass
        return 0
    except _input_errors() as exc:
        if debug:
            traceback.print_exc()
        print(f"{PROG}: error: {_message(exc)}", file=sys.stderr)
        return 2
    except Exception as exc:  # an unexpected failure: still one line unless --debug
        if debug:
            traceback.print_exc()
        print(f"{PROG}: error: {type(exc).__name__}: {exc}"
              + ("" if debug else " (run with --debug for the traceback)"), file=sys.stderr)
        return 1


def _message(exc: BaseException) -> str:
    if isinstance(exc, OSError) and not isinstance(exc, InputError):
        where = exc.filename if exc.filename is not None else ""
        what = exc.strerror or str(exc)
        return f"{where}: {what}" if where else what
    return str(exc)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
