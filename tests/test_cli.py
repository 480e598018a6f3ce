"""The command line, run for real in a subprocess: `python -m planetmodes` and, when it is
installed, the `planetmodes` console script."""

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import planetmodes as pm
from planetmodes.classify import degenerate_groups
from planetmodes.config import load_toml

EXAMPLE = ["--example", "eritenel-parker-2009"]

# Table 2 of Eritenel & Parker (2009), 4 planets.
PAPER_4 = [(953, "R-A"), (3120, "T-T"), (3120, "T-T"), (3251, "R-A"), (3743, "R-A"),
           (5426, "T-T"), (5426, "T-T"), (8177, "P"), (8537, "T-T"), (8537, "T-T")]
PAPER_5 = [(1011, "R-A"), (3068, "T-T"), (3068, "T-T"), (3114, "R-A"), (3670, "R-A"),
           (5184, "T-T"), (5184, "T-T"), (8177, "P"), (8177, "P"), (8506, "R-A")]


def _console_script():
    found = shutil.which("planetmodes")
    if found:
        return found
    local = Path(sys.executable).parent / "planetmodes"
    return str(local) if local.exists() else None


MODULE = [sys.executable, "-m", "planetmodes"]
SCRIPT = _console_script()
LAUNCHERS = [pytest.param(MODULE, id="python-m")] + (
    [pytest.param([SCRIPT], id="console-script")] if SCRIPT else
    [pytest.param(None, id="console-script",
                  marks=pytest.mark.skip(reason="console script not installed (make build)"))])


def run(*args, launcher=MODULE, cwd=None, timeout=300):
    return subprocess.run([*launcher, *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=timeout)


def table_rows(text):
    """(mode, Hz, type, multiplicity, purity) of each row of a printed mode table."""
    rows = []
    for line in text.splitlines():
        m = re.match(r"^\s*(\d+)\s+([\d.]+)\s+(R-A|T-T|P|mixed)\s+(\d+)\s+([\d.]+)\s*$", line)
        if m:
            rows.append((int(m[1]), float(m[2]), m[3], int(m[4]), float(m[5])))
    return rows


def _gear_part(cfg):
    """A config without its study tables (the example config carries [montecarlo], [sweep])."""
    return {k: v for k, v in cfg.items() if k not in ("montecarlo", "sweep")}


@pytest.fixture(scope="module")
def gear_toml(tmp_path_factory):
    path = tmp_path_factory.mktemp("cfg") / "gear.toml"
    proc = run("example", "eritenel-parker-2009")
    assert proc.returncode == 0, proc.stderr
    # the gear alone: these tests add their own study tables
    path.write_text(proc.stdout.split("# ---- studies")[0])
    return path


def _with_line_replaced(src: Path, dst: Path, table: str, key: str, value: str) -> Path:
    """Copy a TOML file, replacing `key = ...` inside [table] (first occurrence)."""
    out, current, done = [], None, False
    for line in src.read_text().splitlines():
        head = re.match(r"^\[+([^\]]+)\]+", line)
        if head:
            current = head.group(1)
        if not done and current == table and re.match(rf"^{key}\s*=", line):
            line = f"{key} = {value}"
            done = True
        out.append(line)
    assert done
    dst.write_text("\n".join(out) + "\n")
    return dst


# ---- example ---------------------------------------------------------------------------------
@pytest.mark.parametrize("launcher", LAUNCHERS)
def test_example_prints_a_commented_config_that_loads_back(launcher, tmp_path):
    proc = run("example", "eritenel-parker-2009", launcher=launcher)
    assert proc.returncode == 0, proc.stderr
    text = proc.stdout
    assert text.startswith("#")
    assert "Eritenel & Parker" in text and "2.512" in text
    assert "# kg" in text and "N/m" in text        # per-field unit comments
    path = tmp_path / "gear.toml"
    path.write_text(text)
    assert _gear_part(load_toml(path)) == pm.examples.eritenel_parker_2009_config(4)


def test_example_planets_option(tmp_path):
    proc = run("example", "eritenel-parker-2009", "--planets", "5")
    assert proc.returncode == 0, proc.stderr
    path = tmp_path / "gear5.toml"
    path.write_text(proc.stdout)
    cfg = load_toml(path)
    assert cfg["planets"] == 5 and len(cfg["planet_angles_deg"]) == 5
    assert _gear_part(cfg) == pm.examples.eritenel_parker_2009_config(5)


def test_example_unknown_name_is_a_usage_error():
    proc = run("example", "no-such-gear")
    assert proc.returncode == 2
    assert "planetmodes: error:" in proc.stderr and "no-such-gear" in proc.stderr


# ---- modes -----------------------------------------------------------------------------------
@pytest.mark.parametrize("launcher", LAUNCHERS)
def test_modes_table_reproduces_table_2(launcher):
    proc = run("modes", *EXAMPLE, launcher=launcher)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    assert "mode" in proc.stdout and "frequency (Hz)" in proc.stdout
    rows = table_rows(proc.stdout)
    assert len(rows) == 42                      # all modes by default
    assert [r[0] for r in rows] == list(range(1, 43))
    for (mode, hz, typ, mult, purity), (paper_hz, paper_type) in zip(rows, PAPER_4):
        assert abs(hz - paper_hz) / paper_hz < 1e-3, (mode, hz, paper_hz)
        assert typ == paper_type
        assert mult == (2 if typ == "T-T" else 1)
        assert purity > 0.999
    assert "952.8" in proc.stdout and "3120.9" in proc.stdout


def test_modes_from_file_matches_example_and_count(gear_toml):
    a = run("modes", gear_toml, "--count", "10")
    b = run("modes", *EXAMPLE, "--count", "10")
    assert a.returncode == 0 and b.returncode == 0, a.stderr + b.stderr
    assert table_rows(a.stdout) == table_rows(b.stdout)
    assert len(table_rows(a.stdout)) == 10


def test_modes_five_planets_table():
    proc = run("modes", *EXAMPLE, "--planets", "5", "--count", "10")
    assert proc.returncode == 0, proc.stderr
    rows = table_rows(proc.stdout)
    assert [r[2] for r in rows] == [t for _, t in PAPER_5]
    for r, (hz, _) in zip(rows, PAPER_5):
        assert abs(r[1] - hz) / hz < 1e-3
    assert rows[7][3] == 2                      # planet modes: multiplicity p - 3


def test_modes_json_schema():
    proc = run("modes", *EXAMPLE, "--format", "json")
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    assert set(doc) == {"gear", "planets", "method", "modes"}
    assert doc["gear"] == "eritenel-parker-2009"
    assert doc["planets"] == 4
    assert doc["method"] == "structured"   # auto: the structured solver, the gear is tuned
    assert len(doc["modes"]) == 42
    types = {"rotational-axial", "translational-tilting", "planet", "mixed"}
    for k, m in enumerate(doc["modes"]):
        assert set(m) == {"mode", "frequency_hz", "type", "multiplicity", "purity"}
        assert m["mode"] == k + 1
        assert isinstance(m["frequency_hz"], float) and m["frequency_hz"] > 0
        assert m["type"] in types
        assert isinstance(m["multiplicity"], int) and m["multiplicity"] >= 1
        assert 0.0 <= m["purity"] <= 1.0 + 1e-12
    f = [m["frequency_hz"] for m in doc["modes"]]
    assert f == sorted(f)
    expected = pm.examples.eritenel_parker_2009(4).modes().frequencies_hz
    np.testing.assert_allclose(f, expected, rtol=1e-12)


def test_modes_json_count_and_method_full():
    proc = run("modes", *EXAMPLE, "--format", "json", "--count", "3", "--method", "full")
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    assert doc["method"] == "full" and len(doc["modes"]) == 3
    assert [m["type"] for m in doc["modes"]] == ["rotational-axial", "translational-tilting",
                                                 "translational-tilting"]
    assert abs(doc["modes"][0]["frequency_hz"] - 952.77) < 0.05


def test_modes_csv():
    proc = run("modes", *EXAMPLE, "--format", "csv", "--count", "5")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert lines[0] == "mode,frequency_hz,type,multiplicity,purity"
    assert len(lines) == 6
    first = lines[1].split(",")
    assert first[0] == "1" and first[2] == "rotational-axial" and first[3] == "1"
    assert abs(float(first[1]) - 952.77) < 0.05


# ---- errors ----------------------------------------------------------------------------------
@pytest.mark.parametrize("launcher", LAUNCHERS)
def test_bad_field_gives_one_line_and_exit_2(launcher, gear_toml, tmp_path):
    bad = _with_line_replaced(gear_toml, tmp_path / "bad.toml", "sun", "mass", "-1")
    proc = run("modes", bad, launcher=launcher)
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr.strip() == "planetmodes: error: sun.mass: must be > 0, got -1.0"
    assert "Traceback" not in proc.stderr


@pytest.mark.parametrize("where", ["before", "after"])
def test_debug_shows_the_traceback(where, gear_toml, tmp_path):
    bad = _with_line_replaced(gear_toml, tmp_path / "bad.toml", "sun", "mass", "-1")
    args = ["--debug", "modes", bad] if where == "before" else ["modes", bad, "--debug"]
    proc = run(*args)
    assert proc.returncode == 2
    assert "Traceback (most recent call last)" in proc.stderr
    assert "ConfigError" in proc.stderr
    assert proc.stderr.strip().splitlines()[-1] == "planetmodes: error: sun.mass: must be > 0, got -1.0"


def test_missing_file(tmp_path):
    proc = run("modes", tmp_path / "nope.toml")
    assert proc.returncode == 2
    assert "planetmodes: error:" in proc.stderr and "nope.toml" in proc.stderr
    assert "no such file" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_toml_syntax_error_names_the_file(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("planets = = 4\n")
    proc = run("modes", path)
    assert proc.returncode == 2
    assert "broken.toml" in proc.stderr and "invalid TOML" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_missing_field_names_it(gear_toml, tmp_path):
    text = "\n".join(l for l in gear_toml.read_text().splitlines() if not l.startswith("helix_angle_deg"))
    path = tmp_path / "nohelix.toml"
    path.write_text(text)
    proc = run("modes", path)
    assert proc.returncode == 2
    assert proc.stderr.startswith("planetmodes: error: helix_angle_deg:")


def test_structured_solver_on_a_mistuned_gear_is_bad_input(gear_toml, tmp_path):
    path = tmp_path / "mistuned.toml"
    path.write_text(gear_toml.read_text() + "\n[[planet_overrides]]\nplanet = 2\nmass = 0.25\n")
    proc = run("modes", path, "--method", "structured")
    assert proc.returncode == 2
    assert "planetmodes: error:" in proc.stderr and "mistuned" in proc.stderr
    assert "Traceback" not in proc.stderr
    ok = run("modes", path, "--format", "json", "--count", "12")   # auto picks the full solver
    assert ok.returncode == 0, ok.stderr
    assert json.loads(ok.stdout)["method"] == "full"


@pytest.mark.parametrize("args", [
    ["bogus-command"],
    ["modes", "--example", "eritenel-parker-2009", "--format", "xml"],
    ["modes", "--example", "eritenel-parker-2009", "--count", "-1"],
    ["modes", "--example", "eritenel-parker-2009", "--planets", "0"],
    ["modes"],
    [],
])
def test_usage_errors_exit_2(args):
    proc = run(*args)
    assert proc.returncode == 2
    assert "planetmodes: error:" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_planets_without_example_and_config_with_example(gear_toml):
    proc = run("modes", gear_toml, "--planets", "5")
    assert proc.returncode == 2 and "--planets" in proc.stderr
    proc = run("modes", gear_toml, *EXAMPLE)
    assert proc.returncode == 2 and "not both" in proc.stderr


def test_version_and_help():
    proc = run("--version")
    assert proc.returncode == 0 and pm.__version__ in proc.stdout
    proc = run("--help")
    assert proc.returncode == 0
    for command in ("example", "modes", "plot-mode", "plot-spectrum", "report", "montecarlo",
                    "sweep", "plot-study"):
        assert command in proc.stdout


# ---- pictures --------------------------------------------------------------------------------
MAGIC = {".png": b"\x89PNG\r\n\x1a\n", ".pdf": b"%PDF", ".gif": b"GIF8"}


@pytest.mark.parametrize("suffix", [".png", ".svg", ".pdf"])
def test_plot_mode_formats(suffix, tmp_path, gear_toml):
    out = tmp_path / f"mode8{suffix}"
    proc = run("plot-mode", gear_toml, "--mode", "8", "-o", out)
    assert proc.returncode == 0, proc.stderr
    data = out.read_bytes()
    if suffix == ".svg":
        text = data.decode()
        assert "<svg" in text
        assert "8176.5 Hz" in text and "planet (P)" in text   # the title, as text
    else:
        assert data.startswith(MAGIC[suffix])
    assert len(data) > 10_000


def test_plot_mode_png_is_a_sized_picture(tmp_path):
    from PIL import Image

    out = tmp_path / "pair.png"
    proc = run("plot-mode", *EXAMPLE, "--mode", "2", "-o", out, "--dpi", "80")
    assert proc.returncode == 0, proc.stderr
    with Image.open(out) as im:
        w, h = im.size
    assert w > 700 and h > 500 and h > 0.45 * w     # two rows for the T-T pair


def test_plot_mode_gif_animation(tmp_path):
    from PIL import Image

    out = tmp_path / "mode1.gif"
    proc = run("plot-mode", *EXAMPLE, "--mode", "1", "-o", out, "--frames", "8", "--dpi", "50")
    assert proc.returncode == 0, proc.stderr
    assert out.read_bytes().startswith(MAGIC[".gif"])
    with Image.open(out) as im:
        assert im.n_frames == 8


@pytest.mark.parametrize("args, needle", [
    (["--mode", "0"], "--mode"),
    (["--mode", "43"], "--mode: must be between 1 and 42, got 43"),
    (["--mode", "1", "-o", "x.jpg"], "unknown picture format"),
])
def test_plot_mode_bad_arguments(args, needle, tmp_path):
    if "-o" not in args:
        args = args + ["-o", str(tmp_path / "m.png")]
    proc = run("plot-mode", *EXAMPLE, *args, cwd=tmp_path)
    assert proc.returncode == 2
    assert needle in proc.stderr
    assert "Traceback" not in proc.stderr


def test_plot_spectrum(tmp_path, gear_toml):
    out = tmp_path / "spectrum.svg"
    proc = run("plot-spectrum", gear_toml, "-o", out, "--max-hz", "12000")
    assert proc.returncode == 0, proc.stderr
    text = out.read_text()
    assert "natural frequency (Hz)" in text
    assert "rotational-axial (R-A)" in text and "planet (P)" in text
    assert "up to 12000 Hz" in text
    png = tmp_path / "spectrum.png"
    assert run("plot-spectrum", *EXAMPLE, "-o", png).returncode == 0
    assert png.read_bytes().startswith(MAGIC[".png"])


# ---- report ----------------------------------------------------------------------------------
EXTERNAL = re.compile(r"""(?:src|href)\s*=\s*["']?\s*(?:https?:)?//|<link\b|<script\b|@import|url\(\s*["']?(?:https?:)?//""",
                      re.I)


def _groups(max_modes=None, max_hz=None, planets=4):
    modes = pm.examples.eritenel_parker_2009(planets).modes()
    f = modes.frequencies_hz
    return [g for g in degenerate_groups(modes.eigenvalues)
            if (max_modes is None or g[0] < max_modes) and (max_hz is None or f[g[0]] <= max_hz)]


def test_report_is_self_contained_html(tmp_path, gear_toml):
    out = tmp_path / "report.html"
    proc = run("report", gear_toml, "-o", out, "--max-modes", "10")
    assert proc.returncode == 0, proc.stderr
    text = out.read_text(encoding="utf-8")
    assert text.lstrip().lower().startswith("<!doctype html>") and text.rstrip().endswith("</html>")
    assert not EXTERNAL.search(text), EXTERNAL.search(text)
    assert "<style>" in text
    # the mode table: all 42 rows, with the paper's values and types
    table = text[text.index('<table class="modes">'):text.index("</table>")]
    assert table.count("<tr class=") == 42
    assert "<td>952.8</td>" in table and "<td>3120.9</td>" in table
    for code in ("R-A", "T-T", "P"):
        assert f">{code}</td>" in table
    # the config as TOML text
    assert "[sun_mesh]" in text and "base_radius = 0.024" in text
    # one picture per drawn mode group, plus the spectrum
    groups = _groups(max_modes=10)
    assert len(groups) == 7                                 # 1, 2-3, 4, 5, 6-7, 8, 9-10
    assert text.count('<img class="mode-shape"') == len(groups)
    assert text.count('<img class="spectrum"') == 1
    assert text.count("<img") == len(groups) + 1
    for g in groups:
        assert f'id="mode-{g[0] + 1}"' in text
    assert 'href="#mode-9"' in text                         # table rows link to their figure


def test_report_max_hz_and_inline_svg(tmp_path):
    out = tmp_path / "report.html"
    proc = run("report", *EXAMPLE, "-o", out, "--max-hz", "6000", "--image-format", "svg")
    assert proc.returncode == 0, proc.stderr
    text = out.read_text(encoding="utf-8")
    groups = _groups(max_modes=20, max_hz=6000)
    assert len(groups) == 5
    assert text.count('<svg class="mode-shape"') == len(groups)
    assert "<img" not in text
    assert "http" not in text                               # no namespace or metadata URLs either
    assert not EXTERNAL.search(text)


# ---- studies ---------------------------------------------------------------------------------
MC_TABLE = """
[montecarlo]
samples = 500
seed = 7

[[montecarlo.perturbations]]
path = "sun_mesh.stiffness"
distribution = "normal"
rel_std = 0.05
per_planet = true

[[montecarlo.perturbations]]
path = "planet_angles_deg"
distribution = "normal"
std = 0.1
"""


@pytest.fixture(scope="module")
def mc_toml(gear_toml):
    path = gear_toml.parent / "mc.toml"
    path.write_text(gear_toml.read_text() + MC_TABLE)
    return path


@pytest.fixture(scope="module")
def study_npz(mc_toml):
    out = mc_toml.parent / "study.npz"
    proc = run("montecarlo", mc_toml, "--samples", "64", "--seed", "3", "--out", out,
               "--quiet", "--threads", "2")
    assert proc.returncode == 0, proc.stderr
    return out, proc


@pytest.fixture(scope="module")
def sweep_npz(gear_toml):
    out = gear_toml.parent / "sweep.npz"
    proc = run("sweep", gear_toml, "--path", "ring_mesh.stiffness", "--values", "5e9", "5e10", "12",
               "--log", "--out", out)
    assert proc.returncode == 0, proc.stderr
    return out, proc


def test_montecarlo_runs_saves_and_summarizes(study_npz):
    out, proc = study_npz
    res = pm.MonteCarloResult.load(out)
    assert res.samples == 64 and res.seed == 3
    assert res.accepted + sum(res.rejected.values()) == 64
    assert res.parameter_names[:1] == ["sun_mesh.stiffness@1"]
    assert "64 samples accepted" in proc.stdout or "of 64 samples" in proc.stdout
    assert "nominal_hz" in proc.stdout and "std_hz" in proc.stdout
    summary = [l for l in proc.stdout.splitlines() if re.match(r"^\s+\d+\s+(R-A|T-T|P)\s", l)]
    assert len(summary) == 42
    assert "952.77" in summary[0] and "R-A" in summary[0]
    assert "splitting" in proc.stdout
    assert proc.stderr == ""                        # --quiet (and not a terminal): no bar


def test_montecarlo_is_reproducible(mc_toml, study_npz, tmp_path):
    again = tmp_path / "again.npz"
    proc = run("montecarlo", mc_toml, "--samples", "64", "--seed", "3", "--out", again, "--quiet")
    assert proc.returncode == 0, proc.stderr
    a, b = pm.MonteCarloResult.load(study_npz[0]), pm.MonteCarloResult.load(again)
    np.testing.assert_array_equal(a.parameters, b.parameters)
    np.testing.assert_array_equal(a.eigenvalues, b.eigenvalues)


def test_montecarlo_without_table_is_bad_input(tmp_path):
    proc = run("montecarlo", *EXAMPLE, "--out", tmp_path / "x.npz")
    assert proc.returncode == 2
    assert proc.stderr.startswith("planetmodes: error: montecarlo: required table is missing")
    assert "[[montecarlo.perturbations]]" in proc.stderr and proc.stderr.count("\n") == 1


def test_montecarlo_bad_perturbation_names_the_field(gear_toml, tmp_path):
    path = tmp_path / "badmc.toml"
    path.write_text(gear_toml.read_text() + MC_TABLE.replace('"sun_mesh.stiffness"', '"sun_mesh.bogus"'))
    proc = run("montecarlo", path, "--samples", "8", "--out", tmp_path / "x.npz", "--quiet")
    assert proc.returncode == 2
    assert "planetmodes: error:" in proc.stderr and "bogus" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_sweep_runs_and_saves(sweep_npz):
    out, proc = sweep_npz
    res = pm.SweepResult.load(out)
    assert res.paths == ["ring_mesh.stiffness"]
    np.testing.assert_allclose(res.values[:, 0], np.geomspace(5e9, 5e10, 12))
    assert res.tracked_frequencies_hz.shape == (12, 42)
    assert "swept ring_mesh.stiffness over 12 values" in proc.stdout


@pytest.mark.parametrize("args, needle", [
    (["--path", "ring_mesh.bogus", "--values", "1e9", "2e9", "3"], "ring_mesh.bogus"),
    (["--path", "ring_mesh.stiffness", "--values", "1e9", "2e9", "1"], "COUNT must be >= 2"),
    (["--path", "ring_mesh.stiffness", "--values", "0", "2e9", "3", "--log"], "> 0 with --log"),
    (["--path", "ring_mesh.stiffness", "--values", "a", "2e9", "3"], "must be numbers"),
])
def test_sweep_bad_input(args, needle, tmp_path):
    proc = run("sweep", *EXAMPLE, *args, "--out", tmp_path / "s.npz")
    assert proc.returncode == 2
    assert needle in proc.stderr and "planetmodes: error:" in proc.stderr
    assert "Traceback" not in proc.stderr


@pytest.mark.parametrize("kind", ["auto", "distributions", "splitting", "correlation"])
def test_plot_study_montecarlo(kind, study_npz, tmp_path):
    out = tmp_path / f"study-{kind}.svg"
    proc = run("plot-study", study_npz[0], "-o", out, "--kind", kind)
    assert proc.returncode == 0, proc.stderr
    text = out.read_text()
    expected = {"auto": "deviation from the nominal frequency (%)",
                "distributions": "deviation from the nominal frequency (%)",
                "splitting": "relative splitting", "correlation": "correlation coefficient"}[kind]
    assert expected in text


def test_plot_study_sweep_and_kind_mismatch(sweep_npz, study_npz, tmp_path):
    out = tmp_path / "sweep.png"
    proc = run("plot-study", sweep_npz[0], "-o", out, "--max-hz", "30000")
    assert proc.returncode == 0, proc.stderr
    assert out.read_bytes().startswith(MAGIC[".png"])
    proc = run("plot-study", sweep_npz[0], "-o", out, "--kind", "correlation")
    assert proc.returncode == 2 and "is a sweep result" in proc.stderr
    proc = run("plot-study", study_npz[0], "-o", out, "--kind", "sweep")
    assert proc.returncode == 2 and "is a Monte Carlo result" in proc.stderr


def test_plot_study_rejects_other_files(gear_toml, tmp_path):
    proc = run("plot-study", gear_toml, "-o", tmp_path / "x.png")
    assert proc.returncode == 2 and "not a saved planetmodes study" in proc.stderr
    proc = run("plot-study", tmp_path / "missing.npz", "-o", tmp_path / "x.png")
    assert proc.returncode == 2 and "no such file" in proc.stderr


# ---- in-process entry point --------------------------------------------------------------------
def test_main_returns_exit_codes(capsys):
    from planetmodes.cli import main

    assert main(["modes", *EXAMPLE, "--count", "2"]) == 0
    out = capsys.readouterr().out
    assert "952.8" in out
    assert main(["modes", "/nonexistent/gear.toml"]) == 2
    assert "planetmodes: error:" in capsys.readouterr().err
    # usage errors are a status too: main returns argparse's 2 instead of exiting
    assert main(["modes", *EXAMPLE, "--format", "yaml"]) == 2


def test_example_study_template_options_uncommented_load(tmp_path):
    # the commented `modes` / `max_frequency_hz` lines of the [montecarlo] template,
    # uncommented into the example config, are valid studies
    from planetmodes.studies.montecarlo import MonteCarlo

    proc = run("example", "eritenel-parker-2009")
    assert proc.returncode == 0, proc.stderr
    assert "# modes = 12" in proc.stdout and "# max_frequency_hz" in proc.stdout
    path = tmp_path / "study.toml"
    path.write_text(proc.stdout.replace("# modes = 12", "modes = 12"))
    assert MonteCarlo.from_config(load_toml(path)).modes == 12
    path.write_text(proc.stdout.replace("# max_frequency_hz", "max_frequency_hz"))
    study = MonteCarlo.from_config(load_toml(path))
    assert study.max_frequency_hz == 5000.0 and 1 <= study.modes < 42
