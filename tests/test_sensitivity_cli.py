"""The sensitivity command and pictures."""

import subprocess
import sys

import numpy as np

from planetmodes import examples
from planetmodes.plotting import plot_sensitivity_heatmap, plot_tornado

EXAMPLE = ["--example", "eritenel-parker-2009", "--planets", "4"]


def run(*args):
    return subprocess.run([sys.executable, "-m", "planetmodes", "sensitivity", *args],
                          capture_output=True, text=True)


def test_command_ranks_one_mode_and_draws_it(tmp_path):
    out = tmp_path / "sens.png"
    r = run(*EXAMPLE, "--mode", "8", "--top", "3", "-o", str(out))
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0].startswith("mode 8:") and "planet" in lines[0]
    assert lines[2].split()[0] == "planet.base_radius"   # the largest normalized sensitivity
    assert out.stat().st_size > 1000


def test_command_csv_and_errors(tmp_path):
    r = run(*EXAMPLE, "--mode", "2", "--path", "sun_mesh.stiffness@1", "--path", "helix_angle_deg",
            "--format", "csv")
    assert r.returncode == 0, r.stderr
    rows = r.stdout.strip().splitlines()
    assert rows[0].startswith("mode,frequency_hz,path") and len(rows) == 3
    bad = run(*EXAMPLE, "--path", "sun.nonsense")
    assert bad.returncode == 2 and "sun.nonsense" in bad.stderr
    assert run(*EXAMPLE, "--mode", "99").returncode == 2


def test_figures():
    s = examples.eritenel_parker_2009(4).modes().sensitivity()
    fig = plot_tornado(s, 8, top=6)
    assert len(fig.axes[0].patches) == 6
    fig = plot_sensitivity_heatmap(s, max_modes=12)
    data = fig.axes[0].images[0].get_array()
    assert data.shape == (12, len(s.paths)) and np.allclose(data, s.frequency[:12])


def test_report_has_the_sensitivity_section():
    from planetmodes.report import render_report

    modes = examples.eritenel_parker_2009(4).modes()
    assert '<h2 id="sensitivity">' not in render_report(modes, max_modes=1)   # opt-in
    text = render_report(modes, max_modes=3, sensitivity=True)
    assert '<h2 id="sensitivity">' in text and text.count('<img class="sensitivity"') == 1
    assert "<td class=\"type\">sun.base_radius</td>" in text   # mode 1's top parameter


def test_report_command_with_sensitivity(tmp_path):
    out = tmp_path / "r.html"
    r = subprocess.run([sys.executable, "-m", "planetmodes", "report", *EXAMPLE, "--max-modes", "1",
                        "--sensitivity", "-o", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert '<img class="sensitivity"' in out.read_text()
