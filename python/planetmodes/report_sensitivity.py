"""The sensitivity section of the HTML report (`planetmodes.report`): a heat map of the
normalized sensitivities (theta / f) df/dtheta of the drawn modes against every config
field, and the three most influential fields of each mode."""

from __future__ import annotations

import html

from .export import format_hz

__all__ = ["sensitivity_section", "TOP"]

TOP = 3
"""Fields listed per mode in the report's sensitivity table."""


def sensitivity_section(modes, embed, image_format: str, max_modes: int | None) -> list[str]:
    """HTML parts of the section; `embed(fig, image_format, alt, css_class)` embeds a figure."""
    from .plotting.sensitivity import plot_sensitivity_heatmap

    sens = modes.sensitivity()
    count = len(modes) if max_modes is None else min(max_modes, len(modes))
    rows = ['<table class="modes">', '<thead><tr><th>mode</th><th>frequency (Hz)</th>'
            + "".join(f'<th class="type">parameter {k + 1}</th><th>(&theta;/f) df/d&theta;</th>'
                      for k in range(TOP)) + "</tr></thead><tbody>"]
    for i in range(count):
        cells = "".join(f'<td class="type">{html.escape(r["path"])}</td><td>{r["normalized"]:.4g}</td>'
                        for r in sens.rows(i + 1, TOP))
        rows.append(f"<tr><td>{i + 1}</td><td>{format_hz(modes.frequencies_hz[i])}</td>{cells}</tr>")
    rows.append("</tbody></table>")
    return ['<h2 id="sensitivity">Sensitivities</h2>',
            "<p>Normalized sensitivity (&theta;/f) df/d&theta; of each mode to each config field "
            "(a planet item for every planet at once): the percent change of the frequency per "
            "percent change of the field, exact (from the derivatives of K and M). In a degenerate "
            "group, the splitting rates.</p>",
            '<figure id="sensitivity-figure">',
            embed(plot_sensitivity_heatmap(sens, max_modes=count), image_format,
                  "sensitivity heat map", "sensitivity"),
            f"<figcaption>Modes 1 to {count} against the config fields.</figcaption></figure>",
            "\n".join(rows)]
