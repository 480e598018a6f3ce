"""The command-line commands of what the mesh excites (registered by `planetmodes.cli`)::

    planetmodes phasing CONFIG [--harmonics 6] [--sun-ring-phase 0]
    planetmodes interference CONFIG [--fixed ring --input carrier] --max-rpm 10000
                             [--points 101] [--harmonics 3] [-o interference.png]
    planetmodes response CONFIG (--harmonic L | --dof LABEL) [--amplitude A]
                         [--min-hz 100 --max-hz 20000 --points 400] [--damping 0.02]
                         [--element NAME ...] [-o frf.png]

`phasing` prints, per mesh harmonic, the wavenumber l z_s mod p and the share of its
generalized force on each mode type (the config needs a [teeth] table). `response`
draws and summarizes the forced response to a harmonic of the transmission error
(``--harmonic``, amplitude in m) or to a force on one DOF (``--dof``, N or N m).
"""

from __future__ import annotations

import numpy as np

from .cli_speed import _add_member_args

__all__ = ["add_response_parsers", "MAX_POINTS", "MAX_SPEEDS"]

MAX_POINTS = 20000
"""Most frequencies of a response from the command line."""
MAX_SPEEDS = 2000
"""Most speeds of an interference diagram from the command line."""


def _cli():
    from . import cli

    return cli


def add_response_parsers(sub, common) -> None:
    """The phasing and response commands."""
    cli = _cli()
    p = sub.add_parser("phasing", parents=[common], help="what each mesh harmonic excites",
                       description="Per mesh harmonic: its wavenumber across the planets and the "
                       "share of its generalized force on each mode type (needs [teeth]).")
    cli._add_config_args(p)
    p.add_argument("--harmonics", type=cli._int_in(1, 100), default=6, metavar="L",
                   help="harmonics 1..L (default 6)")
    p.add_argument("--sun-ring-phase", type=float, default=0.0, metavar="G",
                   help="phase of the ring-planet mesh relative to the sun-planet mesh of planet 1, "
                   "mesh cycles (tooth geometry; default 0)")
    p.set_defaults(func=cmd_phasing)

    p = sub.add_parser("interference", parents=[common], help="interference diagram (needs [teeth])",
                       description="The Campbell diagram with the mesh-harmonic lines, every "
                       "crossing marked excited or suppressed by the mesh excitation's participation.")
    cli._add_config_args(p)
    _add_member_args(p)
    p.add_argument("--max-rpm", type=cli._positive_float, required=True, metavar="RPM")
    p.add_argument("--points", type=cli._int_in(2, MAX_SPEEDS), default=101, metavar="N")
    p.add_argument("--harmonics", type=cli._int_in(1, 100), default=3, metavar="H")
    p.add_argument("--sun-ring-phase", type=float, default=0.0, metavar="G")
    p.add_argument("-o", "--output", metavar="FILE", help="picture file (.png, .svg or .pdf)")
    p.add_argument("--dpi", type=cli._dpi(), default=150)
    p.set_defaults(func=cmd_interference)

    p = sub.add_parser("response", parents=[common], help="forced response (frequency response)",
                       description="The steady response to one harmonic of the transmission error "
                       "of the meshes (--harmonic) or to a force on one DOF (--dof), with modal "
                       "damping; draws magnitude and phase and prints the peaks.")
    cli._add_config_args(p)
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("--harmonic", type=cli._int_in(1, 100), metavar="L",
                      help="mesh harmonic l (needs [teeth]); --amplitude in m (default 1e-6)")
    what.add_argument("--dof", metavar="LABEL", help="a DOF label such as sun.beta; --amplitude in "
                      "N or N m (default 1)")
    p.add_argument("--amplitude", type=float, metavar="A")
    p.add_argument("--min-hz", type=cli._positive_float, default=100.0, metavar="F")
    p.add_argument("--max-hz", type=cli._positive_float, default=2.0e4, metavar="F")
    p.add_argument("--points", type=cli._int_in(2, MAX_POINTS), default=400, metavar="N")
    p.add_argument("--damping", type=float, default=0.02, metavar="ZETA",
                   help="modal damping ratio of every mode (default 0.02)")
    p.add_argument("--element", action="append", metavar="NAME",
                   help="also draw the force of this spring (e.g. sun_mesh.planet1); repeatable")
    p.add_argument("-o", "--output", metavar="FILE", help="picture file (.png, .svg or .pdf)")
    p.add_argument("--dpi", type=cli._dpi(), default=150)
    p.set_defaults(func=cmd_response)


def cmd_phasing(args) -> int:
    gear, name = _cli()._load_gear(args)
    part = gear.mesh_participation(range(1, args.harmonics + 1), gear.operating_point(),
                                   sun_ring_phase=args.sun_ring_phase)
    z = gear.to_dict()["teeth"]
    print(f"{name}: {gear.planets} planets, teeth sun {z['sun']}, ring {z['ring']}, planet {z['planet']}; "
          "share of each harmonic's generalized force per mode type")
    print(part.table())
    bad = [r for r in gear.assembly_check() if not r["ok"]]
    for r in bad:
        print(f"note: planet {r['planet']} at {r['angle_deg']:.4g} deg cannot be assembled with these "
              f"tooth counts (nearest: {r['nearest_deg']:.4g} deg)")
    return 0


def cmd_interference(args) -> int:
    from .interference import interference

    cli = _cli()
    path = cli._figure_path(args.output) if args.output else None
    gear, name = _cli()._load_gear(args)
    r = interference(gear, np.linspace(0.0, args.max_rpm, args.points), args.fixed, args.input,
                     harmonics=args.harmonics, sun_ring_phase=args.sun_ring_phase)
    op = r.campbell.operating
    print(f"{name}: {gear.planets} planets, {op.input} driven, {op.fixed} held; crossings of the modes "
          "with the mesh harmonics (participation relative to the most excited mode)")
    print("  speed (rpm)  mode  type                   whirl     harmonic  frequency (Hz)  participation  excited")
    for c in r.crossings:
        print(f"  {c['speed_rpm']:11.1f}  {c['mode']:4d}  {c['type']:21s}  {str(c['whirl'] or '-'):8s}  "
              f"{c['harmonic']:8d}  {c['frequency_hz']:14.1f}  {c['participation']:13.3g}  {'yes' if c['excited'] else 'no'}")
    if path is not None:
        cli._use_agg()
        cli._save(r.plot(), path, args.dpi)
        print(f"wrote {path}")
    return 0


def cmd_response(args) -> int:
    from .phasing import MeshExcitation
    from .response import ForceExcitation, frequency_response

    cli = _cli()
    path = cli._figure_path(args.output) if args.output else None
    if args.min_hz >= args.max_hz:
        raise cli.InputError(f"--min-hz: must be below --max-hz ({args.max_hz:g}), got {args.min_hz:g}")
    gear, name = _cli()._load_gear(args)
    if args.harmonic is not None:
        amp = 1e-6 if args.amplitude is None else args.amplitude
        exc = MeshExcitation(args.harmonic, amp, operating=gear.operating_point())
        what = f"mesh harmonic {args.harmonic}, transmission error {amp:g} m"
    else:
        amp = 1.0 if args.amplitude is None else args.amplitude
        exc = ForceExcitation(args.dof, amp)
        what = f"force {amp:g} on {args.dof}"
    f = np.geomspace(args.min_hz, args.max_hz, args.points)
    r = frequency_response(gear, exc, f, damping_ratio=args.damping)
    mag = np.abs(r.displacements)
    print(f"{name}: {gear.planets} planets; {what}; damping ratio {args.damping:g}")
    top = np.argsort(-mag.max(axis=0), kind="stable")[:5]
    for d in top:
        i = int(np.argmax(mag[:, d]))
        print(f"  {r.dof_labels[d]:>16s}: peak {mag[i, d]:.4g} at {f[i]:.1f} Hz")
    if path is not None:
        cli._use_agg()
        dofs = [r.dof_labels[int(top[0])]]
        cli._save(r.plot(dofs=dofs, elements=args.element), path, args.dpi)
        print(f"wrote {path}")
    return 0
