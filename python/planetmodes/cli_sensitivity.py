"""The ``sensitivity`` command: which parameters move which frequency.

``planetmodes sensitivity CONFIG [--mode K] [--top N] [--path P ...] [-o sens.png]
[--format table|csv|json]``: with ``--mode`` the ranked table of mode K (1-based) and,
with ``-o``, its tornado plot; without it the heat map of every mode against the
parameters (``-o``) and a one-line summary per mode (its most influential parameter).
Paths default to every config field (`sensitivity.default_paths`).
"""

from __future__ import annotations

__all__ = ["add_sensitivity_parser"]


def add_sensitivity_parser(sub, common) -> None:
    from . import cli

    p = sub.add_parser("sensitivity", parents=[common], help="which parameters move which frequency",
                       description="Exact sensitivities of the natural frequencies to the config's "
                       "parameters (normalized: (theta/f) df/dtheta).")
    cli._add_config_args(p)
    p.add_argument("--mode", type=cli._positive_int, metavar="K",
                   help="one mode, 1-based as in the mode table (default: every mode)")
    p.add_argument("--top", type=cli._positive_int, default=10, metavar="N",
                   help="parameters listed per mode (default: 10)")
    p.add_argument("--path", action="append", metavar="PATH",
                   help="a parameter path (repeatable; default: every config field)")
    p.add_argument("-o", "--output", metavar="FILE",
                   help="a picture (.png, .svg, .pdf): tornado plot with --mode, else heat map")
    p.add_argument("--format", choices=("table", "csv", "json"), default="table")
    p.add_argument("--dpi", type=cli._dpi(), default=150)
    p.add_argument("--method", choices=("auto", "full", "structured"), default="auto")
    p.set_defaults(func=cmd_sensitivity)


def cmd_sensitivity(args) -> int:
    from . import cli

    path = cli._figure_path(args.output) if args.output else None
    _cfg, _name, _gear, modes = cli._gear_and_modes(args)
    if args.mode is not None and args.mode > len(modes):
        raise cli.InputError(f"--mode: the gear has {len(modes)} modes, got {args.mode}")
    sens = modes.sensitivity(args.path)
    if args.format != "table":
        rows = sens.rows(args.mode, args.top)
        from .export import records_to_csv, records_to_json

        print(records_to_csv(rows) if args.format == "csv" else records_to_json(rows), end="")
    elif args.mode is not None:
        print(sens.table(args.mode, args.top))
    else:
        for i in range(len(modes)):
            r = sens.rows(i + 1, 1)[0]
            print(f"mode {i + 1:>3}  {modes.frequencies_hz[i]:>12.6g} Hz  {r['path']:<36} {r['normalized']:>10.4g}")
    if path is not None:
        cli._use_agg()
        from .plotting.sensitivity import plot_sensitivity_heatmap, plot_tornado

        fig = plot_tornado(sens, args.mode, args.top) if args.mode else plot_sensitivity_heatmap(sens)
        cli._save(fig, path, args.dpi)
        print(f"wrote {path}", file=__import__("sys").stderr if args.format != "table" else None)
    return 0
