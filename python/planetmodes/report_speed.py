"""The "At speed" section of the HTML report (`planetmodes.report`), present when the
config has an ``[operating]`` table: the spinning modes at that operating point, and the
Campbell diagram from rest to `SPEED_RANGE` times its speed; with ``[teeth]`` the diagram
is the interference diagram (crossings marked excited or suppressed by the mesh
participation) and the section adds the phasing table of the first `HARMONICS`
harmonics."""

from __future__ import annotations

import html

import numpy as np

__all__ = ["speed_section", "SPEED_RANGE", "SPEEDS", "HARMONICS", "MODES"]

SPEED_RANGE = 1.5
"""The diagram runs from 0 to this factor times the operating speed."""
SPEEDS = 61
"""Speeds of the report's diagram."""
HARMONICS = 3
"""Mesh harmonics of the diagram and the phasing table."""
MODES = 12
"""Spinning modes listed."""


def speed_section(gear, embed, image_format: str) -> list[str]:
    """HTML parts of the section ([] without an ``[operating]`` table or at 0 rpm);
    `embed(fig, image_format, alt, css_class)` embeds a figure."""
    from .campbell import campbell
    from .export import format_hz
    from .interference import interference
    from .schema import short_label

    op = gear.operating_point()
    if op is None or op.speed_rpm == 0.0:
        return []
    teeth = bool(gear.to_dict().get("teeth"))
    modes = gear.modes(operating=op)
    rows = ['<table class="modes">', "<thead><tr><th>mode</th><th>frequency (Hz)</th><th>growth (1/s)</th>"
            '<th class="type">type</th><th class="type">whirl</th><th>purity</th></tr></thead><tbody>']
    for r in modes.rows(MODES):
        rows.append(f"<tr><td>{r['mode']}</td><td>{format_hz(r['frequency_hz'])}</td><td>{r['growth_rate']:.4g}</td>"
                    f'<td class="type">{short_label(r["type"])}</td><td class="type">{r["whirl"] or "-"}</td>'
                    f"<td>{r['purity']:.6f}</td></tr>")
    rows.append("</tbody></table>")
    speeds = np.linspace(0.0, SPEED_RANGE * op.speed_rpm, SPEEDS)
    parts = ['<h2 id="speed">At speed</h2>',
             f"<p>{html.escape(op.input)} at {op.speed_rpm:g} rpm, {html.escape(op.fixed)} held; frequencies "
             f"in the frame turning with the carrier; {'stable' if modes.stable else 'UNSTABLE'}. The "
             f"lowest {MODES} modes:</p>", "\n".join(rows)]
    if teeth:
        diagram = interference(gear, speeds, op.fixed, op.input, harmonics=HARMONICS)
        fig, caption = diagram.plot(), ("Interference diagram: the modes against speed, the mesh-harmonic "
                                        "lines, crossings excited (filled) or suppressed (open) by the "
                                        "participation of that harmonic in that mode.")
        part = gear.mesh_participation(range(1, HARMONICS + 1), op)
        parts += ["<p>Share of each mesh harmonic's generalized force on each mode type "
                  "(k = l z<sub>s</sub> mod p):</p>", f'<pre class="config">{html.escape(part.table())}</pre>']
    else:
        diagram = campbell(gear, speeds, op.fixed, op.input, harmonics=HARMONICS)
        fig, caption = diagram.plot(), "Campbell diagram: the modes against speed (no tooth counts: no order lines)."
    parts += ['<figure id="speed-figure">', embed(fig, image_format, "Campbell diagram", "campbell"),
              f"<figcaption>{caption}</figcaption></figure>"]
    return parts
