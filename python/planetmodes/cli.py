"""The ``planetmodes`` command line (also ``python -m planetmodes``).

Commands::

    planetmodes example eritenel-parker-2009 [--planets 5] > gear.toml
    planetmodes modes CONFIG [--format table|json|csv] [--shapes] [--count N] [--digits D]
                      [--method auto|full|fast|structured]
    planetmodes plot-mode CONFIG --mode 8 -o mode8.png      (.png, .svg, .pdf, or .gif: animation)
    planetmodes plot-spectrum CONFIG -o spectrum.png [--max-hz F|all]
    planetmodes report CONFIG -o report.html [--max-modes N] [--max-hz F] [--sensitivity]
    planetmodes montecarlo CONFIG --out study.npz [--samples N] [--seed S] [--threads T] [--quiet]
                      [--format table|csv|json] [--table summary|splitting|samples|parameters]
    planetmodes sweep CONFIG [--path PATH --values START STOP COUNT [--log] [--relative]]
                      --out sweep.npz [--threads T] [--format table|csv|json] [--table points|veering]
    planetmodes plot-study study.npz -o study.png [--kind distributions|splitting|correlation|sweep]
    planetmodes export study.npz [--table T] [--format csv|json] [-o FILE]
    planetmodes sensitivity CONFIG [--mode 8] [--top N] [--path P ...] [-o sens.png]

Mode numbers (--mode, every table) count from 1, as in the paper's Table 2.
The study commands are in `planetmodes.cli_studies`, the commands at speed (campbell,
modes --speed-rpm) in `planetmodes.cli_speed`.
CONFIG is a TOML file, or ``--example NAME [--planets N]`` for a built-in gear.
Errors in the input (invalid config, missing file, unstable gear) print one line,
``planetmodes: error: <message>``, and exit with status 2; ``--debug`` adds the
traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import traceback
from pathlib import Path

from .export import DIGITS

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


def _max_hz(text: str):
    """--max-hz: a frequency > 0, "all" (None: every mode) or "auto"."""
    if text in ("all", "auto"):
        return None if text == "all" else "auto"
    return _positive_float(text)


def _example_names() -> list[str]:
    from .examples import EXAMPLES

    return sorted(EXAMPLES)


def _add_study_args(p: argparse.ArgumentParser) -> None:
    """The result file and worker threads of a study command (montecarlo, sweep)."""
    p.add_argument("--out", required=True, metavar="FILE", help="result file (.npz)")
    p.add_argument("--threads", type=_positive_int, metavar="T",
                   help="worker threads (default: all cores)")
    p.add_argument("--rtol", type=_positive_float, metavar="R",
                   help="relative error bound of every eigenvalue (default: the config's, else "
                   "1e-6): samples the fast solver cannot resolve to it are solved accurately")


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
    p.add_argument("--method", choices=("auto", "full", "fast", "structured"), default="auto",
                   help="solver (default: auto = structured for a tuned gear, else full; full: "
                        "the accurate factored solve; structured: tuned gears, factored too, "
                        "the same accuracy; fast: K formed)")
    p.add_argument("--shapes", action="store_true",
                   help="with --format csv: the mode shapes in long form (mode, dof, value); "
                   "with --format json: each mode's shape by DOF")
    p.add_argument("--digits", type=_positive_int, default=DIGITS, metavar="D",
                   help=f"significant digits of the frequencies in the table (default {DIGITS}, "
                   "never finer than 0.1 Hz)")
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
    p.add_argument("--max-hz", type=_max_hz, default="auto", metavar="F",
                   help="only frequencies up to F Hz; 'all' for every mode (default: the band "
                   "below the first wide gap of the spectrum, see plot_spectrum)")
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
    p.add_argument("--sensitivity", action="store_true",
                   help="add the sensitivities of the modes to the config fields")
    p.add_argument("--method", choices=("auto", "full", "structured"), default="auto")
    p.set_defaults(func=cmd_report)

    from .cli_studies import add_study_parsers

    add_study_parsers(sub, common)
    from .cli_sensitivity import add_sensitivity_parser

    add_sensitivity_parser(sub, common)
    from .cli_speed import add_speed_parsers  # campbell; modes --speed-rpm

    add_speed_parsers(sub, common)
    from .cli_response import add_response_parsers  # phasing, response

    add_response_parsers(sub, common)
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


def _load_gear(args):
    """(PlanetaryGear, display name) from CONFIG or --example/--planets."""
    from .gear import PlanetaryGear

    cfg, name = _load_config(args)
    return PlanetaryGear.from_dict(cfg), name


def _gear_and_modes(args):
    from .gear import PlanetaryGear

    cfg, name = _load_config(args)
    gear = PlanetaryGear.from_dict(cfg)
    method = getattr(args, "method", "auto")
    if method == "structured":
        why = gear.structured_reason()
        if why is not None:
            raise InputError(f"--method structured: the structured solver {why}; use --method full "
                             "(or --method auto, which picks the solver)")
    modes = gear.modes(method=method)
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
    from .examples import STUDY_TEMPLATES

    sys.stdout.write(dumps_toml(cfg, header_comment=header, comments=True) + "\n" + STUDY_TEMPLATES)
    return 0


def cmd_modes(args) -> int:
    _cfg, name, gear, modes = _gear_and_modes(args)
    rows = modes.rows(args.count)
    if args.format == "json":
        if args.shapes:
            labels = gear.dof_labels()
            for r in rows:
                r["shape"] = dict(zip(labels, modes.shapes[:, r["mode"] - 1].tolist()))
        doc = {"gear": name, "planets": gear.planets, "method": modes.method, "modes": rows}
        if args.shapes:
            doc["shape_units"] = SHAPE_UNITS
        sys.stdout.write(json.dumps(doc, indent=2) + "\n")
    elif args.format == "csv":
        from .export import records_to_csv

        sys.stdout.write(records_to_csv(modes.shape_rows(args.count) if args.shapes else rows))
    else:
        if args.shapes:
            raise InputError("--shapes: only with --format csv or --format json")
        held = f" ({gear.n_dof - gear.n_free} held: {len(modes)} modes)" if gear.n_free < gear.n_dof else ""
        print(f"{name}: {gear.planets} planets, {gear.n_dof} DOFs{held}, {modes.method} solver")
        print(modes.table(args.count, digits=args.digits))
    return 0


SHAPE_UNITS = ("mass-normalized (q^T M q = 1): translations in m/sqrt(kg), rotations in "
               "rad/sqrt(kg m^2)")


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
                 max_hz=args.max_hz, image_format=args.image_format, sensitivity=args.sensitivity)
    print(f"wrote {path}")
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
