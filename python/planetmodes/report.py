"""A self-contained HTML report of a modal analysis.

One file, readable offline: CSS inline, pictures embedded as base64 PNG (or
inline SVG), no scripts and no external references. It holds the gear summary,
the mode table, the spectrum, optionally the sensitivities of the modes to the config
fields, with an ``[operating]`` table the modes at speed and the Campbell (with ``[teeth]``
the interference) diagram (`report_speed`), the shape of every mode up to a count/frequency
limit (a degenerate group drawn once, with its whole canonical basis) and the
config as TOML.
"""

from __future__ import annotations

import base64
import datetime
import html
import io
import re
from pathlib import Path

import numpy as np

from .classify import degenerate_groups
from .export import format_hz
from .plotting.common import close_figure
from .report_sensitivity import sensitivity_section
from .report_speed import speed_section
from .schema import GROUP_RTOL, MIXED, SHORT_CODES, TYPES, short_label

__all__ = ["render_report", "write_report", "report_groups"]

_REST = type("Rest", (), {"speed_rpm": 0.0})()
"""Stands in for a missing operating point (no "At speed" section)."""

_ROW_CLASS = {name: code.lower() for code, name in SHORT_CODES.items()}
"""CSS class of a table row by type ("ra", "tt", "p"; "mixed" for the rest)."""

_CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", Helvetica, Arial, sans-serif;
       margin: 0 auto; max-width: 1250px; padding: 1.2em 2em 3em; color: #1a1a1a;
       line-height: 1.45; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; }
h2 { font-size: 1.25em; border-bottom: 1px solid #ccc; padding-bottom: 0.2em; margin-top: 2em; }
h3 { font-size: 1.05em; margin-bottom: 0.3em; }
p.meta { color: #555; margin-top: 0; }
nav ul { padding-left: 1.2em; }
table.modes { border-collapse: collapse; font-variant-numeric: tabular-nums; font-size: 0.92em; }
table.modes th, table.modes td { padding: 0.2em 0.8em; border-bottom: 1px solid #e4e4e4; }
table.modes th { background: #f2f2f2; text-align: right; }
table.modes td { text-align: right; }
table.modes td.type, table.modes th.type { text-align: left; }
table.modes tr.ra td.type { color: #0072B2; }
table.modes tr.tt td.type { color: #D55E00; }
table.modes tr.p td.type { color: #007a5a; }
table.modes tr.mixed td.type { color: #555; font-style: italic; }
figure { margin: 1em 0 2em; }
figure img, figure svg { max-width: 100%; height: auto; border: 1px solid #eee; }
figcaption { color: #444; font-size: 0.9em; }
pre.config { background: #f7f7f7; border: 1px solid #e0e0e0; padding: 0.8em 1em;
             font-size: 0.82em; overflow-x: auto; }
dl.summary { display: grid; grid-template-columns: max-content auto; gap: 0.15em 1.2em; }
dl.summary dt { font-weight: 600; }
dl.summary dd { margin: 0; }
"""


def _row_class(t: str) -> str:
    return _ROW_CLASS.get(t, MIXED)


def report_groups(modes, max_modes: int | None = 20, max_hz: float | None = None) -> list[np.ndarray]:
    """The degenerate groups drawn in a report: those whose first mode is among the
    lowest `max_modes` modes and at most `max_hz` Hz (None: no limit)."""
    f = modes.frequencies_hz
    out = []
    for g in degenerate_groups(modes.eigenvalues, getattr(modes, "rtol", GROUP_RTOL)):
        i = int(g[0])
        if max_modes is not None and i >= max_modes:
            continue
        if max_hz is not None and f[i] > max_hz:
            continue
        out.append(np.asarray(g, dtype=int))
    return out


def _strip_svg(text: str) -> str:
    """Matplotlib SVG output made fit for inlining in HTML5 (no XML prolog, no metadata,
    no namespace URLs: the HTML parser puts <svg> in the SVG namespace by itself)."""
    text = text[text.index("<svg"):]
    text = re.sub(r"<metadata>.*?</metadata>", "", text, flags=re.S)
    text = re.sub(r'\s+xmlns(:\w+)?="[^"]*"', "", text)
    return text


def _embed(fig, image_format: str, alt: str, css_class: str, dpi: int = 100) -> str:
    buf = io.BytesIO()
    if image_format == "svg":
        fig.savefig(buf, format="svg")
        svg = _strip_svg(buf.getvalue().decode("utf-8"))
        svg = svg.replace("<svg", f'<svg class="{css_class}" role="img" aria-label="{html.escape(alt)}"', 1)
        out = svg
    else:
        fig.savefig(buf, format="png", dpi=dpi)
        data = base64.b64encode(buf.getvalue()).decode("ascii")
        out = (f'<img class="{css_class}" alt="{html.escape(alt)}" '
               f'src="data:image/png;base64,{data}">')
    close_figure(fig)
    return out


def _mode_table(modes, anchors: dict) -> str:
    rows = ['<table class="modes">',
            '<thead><tr><th>mode</th><th>frequency (Hz)</th><th class="type">type</th>'
            '<th>multiplicity</th><th>purity</th><th class="type">shape</th></tr></thead><tbody>']
    for r in modes.rows():
        i = r["mode"] - 1
        link = anchors.get(i)
        cell = f'<a href="#{link}">figure</a>' if link else ""
        rows.append(
            f'<tr class="{_row_class(r["type"])}"><td>{r["mode"]}</td>'
            f'<td>{format_hz(r["frequency_hz"])}</td>'
            f'<td class="type" title="{html.escape(r["type"])}">{short_label(r["type"])}</td>'
            f'<td>{r["multiplicity"]}</td><td>{r["purity"]:.6f}</td>'
            f'<td class="type">{cell}</td></tr>')
    rows.append("</tbody></table>")
    return "\n".join(rows)


def render_report(modes, config: dict | None = None, title: str | None = None,
                  max_modes: int | None = 20, max_hz: float | None = None,
                  image_format: str = "png", sensitivity: bool = False) -> str:
    """The report as one HTML string; see `write_report`."""
    from . import __version__, plotting
    from .toml import dumps_toml

    if image_format not in ("png", "svg"):
        raise ValueError(f"image_format: must be 'png' or 'svg', got {image_format!r}")
    gear = modes.gear
    cfg = config if config is not None else gear.to_dict()
    name = title or cfg.get("name", "gear")
    groups = report_groups(modes, max_modes, max_hz)
    anchors = {}
    for g in groups:
        for i in g:
            anchors[int(i)] = f"mode-{int(g[0]) + 1}"
    f = modes.frequencies_hz
    counts = {t: sum(1 for x in modes.types if x == t) for t in dict.fromkeys(modes.types)}
    type_text = ", ".join(f"{n} {short_label(t)}" for t, n in counts.items())
    limit = []
    if max_modes is not None:
        limit.append(f"the lowest {max_modes} modes")
    if max_hz is not None:
        limit.append(f"up to {max_hz:g} Hz")
    limit_text = " and ".join(limit) if limit else "all modes"
    stamp = datetime.datetime.now().strftime("%Y-%m-%d %H:%M")

    parts = [
        "<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
        f"<title>{html.escape(name)}: vibration modes</title>",
        f"<style>{_CSS}</style>", "</head>", "<body>",
        f"<h1>{html.escape(name)}: vibration modes</h1>",
        f'<p class="meta">planetmodes {html.escape(__version__)} &middot; {stamp} &middot; '
        "Eritenel &amp; Parker (2009) model of a helical planetary gear</p>",
        '<nav><ul><li><a href="#summary">Summary</a></li><li><a href="#table">Mode table</a></li>'
        '<li><a href="#spectrum">Spectrum</a></li>'
        + ('<li><a href="#sensitivity">Sensitivities</a></li>' if sensitivity else "")
        + ('<li><a href="#speed">At speed</a></li>' if (gear.operating_point() or _REST).speed_rpm else "")
        + '<li><a href="#shapes">Mode shapes</a></li>'
        '<li><a href="#config">Configuration</a></li></ul></nav>',
        '<h2 id="summary">Summary</h2>', '<dl class="summary">',
        f"<dt>planets</dt><dd>{gear.planets} at "
        + ", ".join(f"{a:g}" for a in cfg.get("planet_angles_deg", [])) + " deg</dd>",
        f"<dt>degrees of freedom</dt><dd>{gear.n_dof}"
        + (f", {gear.n_dof - gear.n_free} held ({html.escape(', '.join(gear.held_labels()))}): "
           f"{gear.n_free} modes" if gear.n_free < gear.n_dof else "") + "</dd>",
        f"<dt>solver</dt><dd>{html.escape(modes.method)}"
        + (" (held DOFs)" if gear.n_free < gear.n_dof else " (tuned, equally spaced planets)"
           if gear.is_tuned() else " (mistuned or unequally spaced)")
        + "</dd>",
        f"<dt>frequency range</dt><dd>{format_hz(f.min())} Hz to {format_hz(f.max())} Hz</dd>",
        f"<dt>mode types</dt><dd>{html.escape(type_text)}</dd>",
        "</dl>",
        '<h2 id="table">Mode table</h2>',
        "<p>Frequencies, types ("
        + ", ".join(f"{short_label(t)} {t}" for t in TYPES)
        + f"; {MIXED} below the purity threshold), multiplicity of the degenerate group and purity "
        "(kinetic-energy fraction in the ideal subspace of the type), as in Table 2 of the paper.</p>",
        _mode_table(modes, anchors),
        '<h2 id="spectrum">Spectrum</h2>',
        '<figure id="spectrum-figure">',
        _embed(plotting.plot_spectrum(modes), image_format, "spectrum of natural frequencies",
               "spectrum"),
        "<figcaption>Natural frequencies as stems coloured by mode type; stem height is the "
        "type purity, xn marks multiplicity n.</figcaption></figure>",
        *(sensitivity_section(modes, _embed, image_format, max_modes) if sensitivity else []),
        *speed_section(gear, _embed, image_format),
        '<h2 id="shapes">Mode shapes</h2>',
        f"<p>Shapes of {limit_text} ({len(groups)} figure(s); a degenerate group is drawn once "
        "with its whole canonical basis). Front view: the gear plane, undeformed in grey; "
        "side view: tilts and axial motion. Translations and rotations are magnified "
        "independently; the factors are written in each view.</p>",
    ]
    for g in groups:
        i0 = int(g[0])
        members = (f"mode {i0 + 1}" if len(g) == 1 else f"modes {i0 + 1}-{int(g[-1]) + 1}")
        t = modes.types[i0]
        caption = (f"{members.capitalize()}: {format_hz(f[i0])} Hz, {t} ({short_label(t)}), "
                   f"multiplicity {int(modes.multiplicity[i0])}")
        fig = plotting.plot_mode(modes, i0)
        parts += [f'<figure id="mode-{i0 + 1}">', f"<h3>{html.escape(caption)}</h3>",
                  _embed(fig, image_format, caption, "mode-shape"),
                  "</figure>"]
    toml_text = dumps_toml(cfg, comments=True)
    parts += ['<h2 id="config">Configuration</h2>',
              "<p>The gear as a TOML config (normalized: defaults filled in); save it as a "
              "file and run <code>planetmodes modes FILE</code> to reproduce this report's table.</p>",
              f'<pre class="config">{html.escape(toml_text)}</pre>',
              "</body>", "</html>"]
    return "\n".join(parts) + "\n"


def write_report(modes, path, config: dict | None = None, title: str | None = None,
                 max_modes: int | None = 20, max_hz: float | None = None,
                 image_format: str = "png", sensitivity: bool = False) -> Path:
    """Write the HTML report of `modes` to `path` and return the path.

    config: the config dict to show (default the gear's normalized config);
    max_modes / max_hz: which mode shapes to draw (groups whose first mode is among
    the lowest `max_modes` and at most `max_hz` Hz); image_format: "png" (base64)
    or "svg" (inline); sensitivity: add the section of the modes' sensitivities to the
    config fields (`report_sensitivity`). The path is checked first (`_files.check_writable`: an existing
    directory that can be written to), so a bad one fails before the figures are drawn.
    """
    from ._files import check_writable

    path = check_writable(path, "report file")
    text = render_report(modes, config=config, title=title, max_modes=max_modes,
                         max_hz=max_hz, image_format=image_format, sensitivity=sensitivity)
    path.write_text(text, encoding="utf-8")
    return path
