"""Figures: what they draw, not only that a file appears (Agg, no display)."""

import math
import re
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from matplotlib.patches import Circle

import planetmodes as pm
from planetmodes import plotting
from planetmodes.classify import degenerate_groups
from planetmodes.report import render_report, report_groups


@pytest.fixture(scope="module")
def modes4():
    return pm.examples.eritenel_parker_2009(planets=4).modes()


@pytest.fixture(scope="module")
def modes5():
    return pm.examples.eritenel_parker_2009(planets=5).modes()


def _close(fig):
    import matplotlib.pyplot as plt

    plt.close(fig)


def _circles(ax, prefix):
    return [p for p in ax.patches if isinstance(p, Circle) and str(p.get_gid()).startswith(prefix)]


def _gid_centre(ax, gid):
    (c,) = [p for p in ax.patches if isinstance(p, Circle) and p.get_gid() == gid]
    return np.array(c.center)


def _texts(fig):
    out = [t.get_text() for t in fig.texts]
    for ax in fig.axes:
        out += [t.get_text() for t in ax.texts] + [ax.get_title()]
    return out


# ---- mode shapes -----------------------------------------------------------------------------
@pytest.mark.parametrize("planets", [3, 4, 5])
def test_single_mode_front_and_side_view(planets):
    modes = pm.examples.eritenel_parker_2009(planets=planets).modes()
    fig = plotting.plot_mode(modes, 0)
    try:
        assert len(fig.axes) == 2                           # one row: front, side
        front, side = fig.axes
        title = fig._suptitle.get_text()
        assert f"{modes.frequencies_hz[0]:.1f} Hz" in title
        assert "rotational-axial" in title and "multiplicity 1" in title
        # 3 + p body circles deformed, and the same undeformed outlines
        assert len(_circles(front, "body:")) == 3 + planets
        assert len(_circles(front, "outline:")) == 3 + planets
        names = {p.get_gid().split(":", 1)[1] for p in _circles(front, "body:")}
        assert names == set(modes.gear.body_names())
        assert front.get_xlabel() == "x (mm)" and front.get_ylabel() == "y (mm)"
        assert "axial" in side.get_xlabel() and "(mm)" in side.get_ylabel()
        assert [t.get_text() for t in side.get_xticklabels()][:3] == ["sun", "ring", "carrier"]
        # one bar per body and section in the side view
        bars = [l for l in side.get_lines() if str(l.get_gid()).startswith("bar-phi:")]
        assert len(bars) == 3 + planets
        # the magnifications are written on the figure
        texts = _texts(fig)
        assert any(re.match(r"translations x \S+, rotations x \S+", t) for t in texts)
        assert any(re.match(r"axial x \S+, tilts x \S+", t) for t in texts)
        # legend (a figure legend below the rows) names the bodies and the sections
        labels = [t.get_text() for t in fig.legends[0].get_texts()]
        for name in ("undeformed", "sun", "ring", "carrier", "planet"):
            assert name in labels
        assert any("tilt" in lab for lab in labels)
    finally:
        _close(fig)


def test_tt_pair_draws_both_modes(modes4):
    fig = plotting.plot_mode(modes4, 2)                      # second member of the 3121 Hz pair
    try:
        assert len(fig.axes) == 4                            # two rows
        title = fig._suptitle.get_text()
        assert title.startswith("Modes 2-3:")
        assert "3120.9 Hz" in title and "translational-tilting (T-T)" in title
        assert "multiplicity 2" in title
        assert "mode 2" in fig.axes[0].get_title() and "mode 3" in fig.axes[2].get_title()
        for ax in fig.axes[::2]:
            assert len(_circles(ax, "body:")) == 7
        # (v, R v): the ring moves along x in the first member and along -y in the second
        d1 = _gid_centre(fig.axes[0], "body:ring") - _gid_centre(fig.axes[0], "outline:ring")
        d2 = _gid_centre(fig.axes[2], "body:ring") - _gid_centre(fig.axes[2], "outline:ring")
        assert np.linalg.norm(d1) > 1.0                      # mm, visibly displaced
        np.testing.assert_allclose(d2, [d1[1], -d1[0]], atol=1e-6 * np.linalg.norm(d1))
    finally:
        _close(fig)


def test_group_false_and_given_axes(modes4):
    fig = plotting.plot_mode(modes4, 1, group=False)
    try:
        assert len(fig.axes) == 2 and fig._suptitle.get_text().startswith("Mode 2:")
    finally:
        _close(fig)
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    try:
        assert plotting.plot_mode(modes4, 7, ax=ax) is fig
        assert len(_circles(ax, "body:")) == 7
        assert "8176.5 Hz" in ax.get_title() and "P" in ax.get_title()
    finally:
        _close(fig)


def test_planet_group_draws_its_basis_capped_at_four():
    m5 = pm.examples.eritenel_parker_2009(planets=5).modes()
    i = int(m5.indices("P")[0])
    fig = plotting.plot_mode(m5, i)
    try:
        assert len(fig.axes) == 4 and "multiplicity 2" in fig._suptitle.get_text()
    finally:
        _close(fig)
    cfg8 = pm.examples.eritenel_parker_2009_config(planets=4)   # 8 planets need a wider sun
    cfg8.update(planets=8, planet_angles_deg=[45.0 * i for i in range(8)])
    cfg8["sun"]["base_radius"], cfg8["ring"]["base_radius"] = 0.028, 0.060
    m8 = pm.PlanetaryGear.from_dict(cfg8).modes()
    i = int(m8.indices("P")[0])
    assert m8.multiplicity[i] == 5
    fig = plotting.plot_mode(m8, i)
    try:
        assert len(fig.axes) == 8                            # 4 rows of 2
        title = fig._suptitle.get_text()
        assert "multiplicity 5" in title and "first 4 of 5 shown" in title
        assert len(_circles(fig.axes[0], "body:")) == 11
    finally:
        _close(fig)


def test_planet_mode_keeps_central_members_still(modes4):
    i = int(modes4.indices("P")[0])
    fig = plotting.plot_mode(modes4, i)
    try:
        front = fig.axes[0]
        for name in ("sun", "ring", "carrier"):
            np.testing.assert_allclose(_gid_centre(front, f"body:{name}"),
                                       _gid_centre(front, f"outline:{name}"), atol=1e-9)
        moved = [np.linalg.norm(_gid_centre(front, f"body:planet{k}") - _gid_centre(front, f"outline:planet{k}"))
                 for k in range(1, 5)]
        assert max(moved) > 1.0
    finally:
        _close(fig)


def test_geometry_and_planet_frames(modes4):
    """Planet centres at R(alpha_i)((r_s + r_p) tan Phi_sp, -(r_s + r_p)); planet DOFs turned
    from E^i into the global frame: in an RA mode all planets move alike in their own frames,
    so planet i's drawn displacement is planet 1's turned by alpha_i."""
    gear = modes4.gear
    fig = plotting.plot_mode(modes4, 0)
    try:
        front = fig.axes[0]
        rg = gear.resolved
        d = (rg.bodies[0]["base_radius"] + rg.bodies[3]["base_radius"]) * 1e3
        local = np.array([d * math.tan(rg.phi_sp), -d])
        disp = []
        for k, a in enumerate(gear.planet_angles_rad):
            rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
            c0 = _gid_centre(front, f"outline:planet{k + 1}")
            np.testing.assert_allclose(c0, rot @ local, rtol=1e-12)
            disp.append(_gid_centre(front, f"body:planet{k + 1}") - c0)
        for k, a in enumerate(gear.planet_angles_rad):
            rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
            np.testing.assert_allclose(disp[k], rot @ disp[0], atol=1e-9 * np.linalg.norm(disp[0]))
        # pitch circles: the sun and planet circles touch
        r_sun = [p.radius for p in _circles(front, "outline:sun")][0]
        r_pl = [p.radius for p in _circles(front, "outline:planet1")][0]
        assert abs(np.linalg.norm(rot @ local) - (r_sun + r_pl)) < 1e-9
    finally:
        _close(fig)


def test_mode_index_errors(modes4):
    with pytest.raises(IndexError, match="index"):
        plotting.plot_mode(modes4, 42)
    assert list(plotting.mode_group(modes4, 2)) == [1, 2]
    assert list(plotting.mode_group(modes4, 0)) == [0]


@pytest.mark.parametrize("suffix", ["png", "svg", "pdf"])
def test_saved_mode_files(modes4, tmp_path, suffix):
    fig = plotting.plot_mode(modes4, 1)
    path = tmp_path / f"m.{suffix}"
    fig.savefig(path, dpi=60)
    _close(fig)
    assert path.stat().st_size > 5000


def test_library_figures_do_not_need_pyplot():
    code = ("import sys, planetmodes as pm\n"
            "from planetmodes import plotting\n"
            "m = pm.examples.eritenel_parker_2009(4).modes()\n"
            "fig = plotting.plot_mode(m, 1)\n"
            "fig.savefig(sys.argv[1])\n"
            "plotting.plot_spectrum(m).savefig(sys.argv[1])\n"
            "assert 'matplotlib.pyplot' not in sys.modules\n")
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        proc = subprocess.run([sys.executable, "-c", code, f"{tmp}/x.png"], capture_output=True,
                              text=True, env={"PATH": "/usr/bin:/bin", "MPLBACKEND": "",
                                              "HOME": tmp})
    assert proc.returncode == 0, proc.stderr


# ---- spectrum --------------------------------------------------------------------------------
def test_spectrum_stems_legend_and_multiplicity(modes4):
    fig = plotting.plot_spectrum(modes4, max_hz=None)   # every mode
    try:
        ax = fig.axes[0]
        groups = degenerate_groups(modes4.eigenvalues)
        stems = [c for c in ax.collections if str(c.get_gid()).startswith("stem:")]
        assert len(stems) == len(groups) == 30               # 12 RA + 12 TT pairs + 6 P
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert labels == ["rotational-axial (R-A)", "translational-tilting (T-T)", "planet (P)"]
        marks = [t.get_text() for t in ax.texts if t.get_text().startswith("x")]
        assert marks == ["x2"] * 12
        assert ax.get_xlabel() == "natural frequency (Hz)"
        assert ax.get_xscale() == "log"
        assert [t.get_text() for t in ax.get_yticklabels()] == ["R-A", "T-T", "P"]
        assert "4 planets, 42 modes" in ax.get_title()
        # stems sit at the frequencies
        xs = sorted(float(s.get_segments()[0][0, 0]) for s in stems)
        np.testing.assert_allclose(xs, [modes4.frequencies_hz[g[0]] for g in groups])
    finally:
        _close(fig)


def test_spectrum_max_hz(modes5):
    fig = plotting.plot_spectrum(modes5, max_hz=6000)
    try:
        ax = fig.axes[0]
        stems = [c for c in ax.collections if str(c.get_gid()).startswith("stem:")]
        assert len(stems) == 5                               # 1, 2-3, 4, 5, 6-7
        assert ax.get_xscale() == "linear"
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert labels == ["rotational-axial (R-A)", "translational-tilting (T-T)"]
        assert "up to 6000 Hz" in ax.get_title()
    finally:
        _close(fig)
    fig = plotting.plot_spectrum(modes5, max_hz=9000)
    try:
        marks = [t.get_text() for t in fig.axes[0].texts if t.get_text().startswith("x")]
        f = modes5.frequencies_hz
        pairs = [g for g in degenerate_groups(modes5.eigenvalues) if len(g) == 2 and f[g[0]] <= 9000]
        assert marks.count("x2") == len(pairs) >= 3          # T-T pairs and the planet pair
        assert any(modes5.types[g[0]] == "planet" for g in pairs)
    finally:
        _close(fig)


def test_spectrum_of_a_mistuned_gear_shows_mixed_modes():
    cfg = pm.examples.eritenel_parker_2009_config(4)
    cfg["planet_overrides"] = [{"planet": 2, "mass": 0.3}]
    modes = pm.PlanetaryGear.from_dict(cfg).modes()
    assert "mixed" in modes.types
    fig = plotting.plot_spectrum(modes, max_hz=30e3)
    try:
        labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
        assert any("mixed" in lab for lab in labels)
        assert not [t for t in fig.axes[0].texts if t.get_text().startswith("x")]   # all split
    finally:
        _close(fig)


def test_spectrum_bad_scale(modes4):
    with pytest.raises(ValueError, match="xscale"):
        plotting.plot_spectrum(modes4, xscale="symlog")


# ---- animation -------------------------------------------------------------------------------
def test_animation_gif(modes4, tmp_path):
    from PIL import Image

    path = plotting.animate_mode(modes4, 7, tmp_path / "p.gif", frames=8, dpi=40)
    assert path.read_bytes()[:4] == b"GIF8"
    with Image.open(path) as im:
        assert im.n_frames == 8


def test_animation_without_pillow(modes4, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "PIL", None)
    with pytest.raises(ImportError, match="Pillow"):
        plotting.animate_mode(modes4, 0, tmp_path / "x.gif")
    assert not (tmp_path / "x.gif").exists()


# ---- Modes methods ---------------------------------------------------------------------------
def test_modes_methods_call_plotting(modes4, tmp_path):
    fig = modes4.plot_shape(1)
    assert len(fig.axes) == 4
    _close(fig)
    fig = modes4.plot_spectrum(max_hz=4000)
    assert len([c for c in fig.axes[0].collections if str(c.get_gid()).startswith("stem:")]) == 4
    _close(fig)
    out = modes4.animate(0, tmp_path / "a.gif", frames=4, dpi=30)
    assert out.exists()


# ---- report (in process; the CLI tests check the file) ---------------------------------------
def test_report_groups_and_html(modes4):
    groups = report_groups(modes4, max_modes=8)
    assert [list(g) for g in groups] == [[0], [1, 2], [3], [4], [5, 6], [7]]
    assert len(report_groups(modes4, max_modes=None, max_hz=None)) == 30
    text = render_report(modes4, max_modes=3)
    assert text.count('<img class="mode-shape"') == 2      # mode 1 and the pair 2-3
    assert "Eritenel" in text and "<table" in text


# ---- studies ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def mc_result():
    gear = pm.examples.eritenel_parker_2009(planets=4)
    study = pm.MonteCarlo(gear, [pm.Normal("sun_mesh.stiffness", rel_std=0.05, per_planet=True),
                                 pm.Normal("planet_angles_deg", std=0.1)], samples=300, seed=5)
    return study.run(progress=False)


def test_study_distributions(mc_result):
    fig = plotting.plot_study_distributions(mc_result)
    try:
        ax = fig.axes[0]
        violins = [c for c in ax.collections if str(c.get_gid()).startswith("violin:")]
        assert len(violins) == 10
        assert ax.get_ylabel() == "deviation from the nominal frequency (%)"
        ticks = [t.get_text() for t in ax.get_xticklabels()]
        assert ticks[0].startswith("1\n953 Hz\nR-A")
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert "nominal frequency" in labels and "rotational-axial (R-A)" in labels
    finally:
        _close(fig)
    fig = plotting.plot_study_distributions(mc_result, modes=[7])
    try:
        assert len([c for c in fig.axes[0].collections if str(c.get_gid()).startswith("violin:")]) == 1
    finally:
        _close(fig)


def test_relative_parameter_deviation_is_the_norm_of_relative_deviations():
    gear = pm.examples.eritenel_parker_2009(planets=4)
    res = pm.MonteCarlo(gear, [pm.Normal("ring_mesh.stiffness", rel_std=0.02)], samples=50,
                        seed=1).run(progress=False)
    x = plotting.relative_parameter_deviation(res)
    np.testing.assert_allclose(x, np.abs(res.parameters[:, 0] / 22.3e9 - 1.0), rtol=1e-12)
    res = pm.MonteCarlo(gear, [pm.Normal("planet_angles_deg", std=0.1)], samples=20,
                        seed=1).run(progress=False)
    dev = np.radians(res.parameters - np.array([0.0, 90.0, 180.0, 270.0]))
    np.testing.assert_allclose(plotting.relative_parameter_deviation(res), np.linalg.norm(dev, axis=1),
                               rtol=1e-9)


def test_pair_splitting(mc_result):
    fig = plotting.plot_pair_splitting(mc_result)
    try:
        ax = fig.axes[0]
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert labels[0] == "modes 2-3, T-T, 3121 Hz" and len(labels) == 4
        assert "relative splitting" in ax.get_ylabel()
        assert "relative parameter deviations" in ax.get_xlabel()
        # the faint sample points are the splitting of relative_splitting()
        groups, split = mc_result.relative_splitting()
        pts = ax.get_lines()[0]
        np.testing.assert_allclose(pts.get_ydata(), split[:, 0][np.isfinite(split[:, 0])])
        np.testing.assert_allclose(pts.get_xdata(), plotting.relative_parameter_deviation(mc_result))
    finally:
        _close(fig)


def test_correlation_heatmap(mc_result):
    fig = plotting.plot_correlation(mc_result)
    try:
        ax = fig.axes[0]
        data = ax.images[0].get_array()
        assert data.shape == (len(mc_result.parameter_names), 10)
        expected = np.corrcoef(mc_result.parameters[:, 0], mc_result.tracked_frequencies_hz[:, 0])[0, 1]
        assert abs(data[0, 0] - expected) < 1e-12
        assert np.nanmax(np.abs(data)) <= 1.0
        assert [t.get_text() for t in ax.get_yticklabels()] == mc_result.parameter_names
        assert fig.axes[1].get_ylabel() == "correlation coefficient"
    finally:
        _close(fig)


def test_sweep_plot():
    gear = pm.examples.eritenel_parker_2009(planets=4)
    res = pm.sweep(gear, "ring_mesh.stiffness", np.geomspace(5e9, 5e10, 30))
    fig = plotting.plot_sweep(res)
    try:
        ax = fig.axes[0]
        lines = [l for l in ax.get_lines() if str(l.get_gid()).startswith("mode:")]
        assert len(lines) == 12
        np.testing.assert_allclose(lines[0].get_ydata(), res.tracked_frequencies_hz[:, 0])
        assert ax.get_xscale() == "log"
        assert ax.get_xlabel() == "ring_mesh.stiffness (N/m)"
        assert ax.get_ylabel() == "natural frequency (Hz)"
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert labels[:3] == ["rotational-axial (R-A)", "translational-tilting (T-T)", "planet (P)"]
    finally:
        _close(fig)
    band = list(range(20, 38))
    fig = plotting.plot_sweep(res, modes=band)
    try:
        ax = fig.axes[0]
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        kinds = {e["kind"] for e in res.veering if set(m - 1 for m in e["modes"]) & set(band)}
        assert ("crossing" in labels) == ("crossing" in kinds)
        assert ("veering region" in labels) == ("veering" in kinds)
    finally:
        _close(fig)


def test_sweep_plot_two_parameters():
    gear = pm.examples.eritenel_parker_2009(planets=4)
    res = pm.sweep(gear, ("sun_mesh.stiffness", "ring_mesh.stiffness"),
                   (np.linspace(4e9, 8e9, 4), np.linspace(15e9, 30e9, 3)))
    fig = plotting.plot_sweep(res, max_hz=6000)
    try:
        assert len(fig.axes) == 3
        assert fig.axes[0].get_title().startswith("ring_mesh.stiffness = ")
        lines = [l for l in fig.axes[0].get_lines() if str(l.get_gid()).startswith("mode:")]
        assert len(lines) == 7 and len(lines[0].get_xdata()) == 4
    finally:
        _close(fig)


def test_study_results_carry_their_plots(tmp_path):
    gear = pm.examples.eritenel_parker_2009(4)
    res = pm.MonteCarlo(gear, [pm.Normal("sun_mesh.stiffness", rel_std=0.02, per_planet=True)],
                        200, seed=3).run(progress=False)
    for fig in (res.plot_distributions(), res.plot_pair_splitting(), res.plot_correlation()):
        assert fig.axes and fig.axes[0].get_xlabel()
        fig.savefig(tmp_path / "f.png")
    sw = pm.sweep(gear, "ring_mesh.stiffness", np.geomspace(1e10, 4e10, 6))
    fig = sw.plot()
    assert "ring_mesh.stiffness" in fig.axes[0].get_xlabel()
