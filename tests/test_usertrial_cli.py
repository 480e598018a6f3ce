"""The command line of the first-use trial: the README's sequence runs as written, the
example config carries working study tables, study tables export as CSV/JSON, and the
messages name the flags the user typed."""

import csv
import io
import json
import re
import subprocess
import sys
from pathlib import Path


README = Path(__file__).resolve().parents[1] / "README.md"
MODULE = [sys.executable, "-m", "planetmodes"]
TEST_SAMPLES = 2000
"""The README's Monte Carlo line runs with this many samples here (its text otherwise as written)."""


def run(*args, cwd=None, timeout=600):
    return subprocess.run([*MODULE, *map(str, args)], capture_output=True, text=True, cwd=cwd,
                          timeout=timeout)


def readme_commands() -> list[str]:
    """The `$ planetmodes ...` lines of the README's command-line section, comments removed."""
    text = README.read_text()
    section = text.split("## Command line", 1)[1]
    block = re.search(r"```console\n(.*?)```", section, flags=re.S).group(1)
    lines = [ln[2:] for ln in block.splitlines() if ln.startswith("$ ")]
    return [re.sub(r"\s+#.*$", "", ln).strip() for ln in lines]


def test_readme_command_sequence_runs_as_written(tmp_path):
    commands = readme_commands()
    assert commands[0].startswith("planetmodes example eritenel-parker-2009 > gear.toml")
    assert any(c.startswith("planetmodes montecarlo gear.toml --samples 100000 --seed 7") for c in commands)
    script = ["set -euo pipefail", f'planetmodes() {{ "{sys.executable}" -m planetmodes "$@"; }}']
    for c in commands:
        script.append(c.replace("--samples 100000", f"--samples {TEST_SAMPLES}"))
    proc = subprocess.run(["bash", "-c", "\n".join(script)], cwd=tmp_path, capture_output=True,
                          text=True, timeout=1800)
    assert proc.returncode == 0, proc.stderr[-3000:]
    for name in ("gear.toml", "study.npz", "sweep.npz", "study.png"):
        assert (tmp_path / name).stat().st_size > 0, name


def test_example_config_carries_working_study_tables(tmp_path):
    proc = run("example", "eritenel-parker-2009")
    assert proc.returncode == 0
    (tmp_path / "gear.toml").write_text(proc.stdout)
    import planetmodes as pm
    from planetmodes.studies.sweep import sweep_spec

    cfg = pm.config.load_toml(tmp_path / "gear.toml")
    study = pm.MonteCarlo.from_config(cfg, samples=10)
    assert [p.path for p in study.perturbations] == ["sun_mesh.stiffness", "ring_mesh.stiffness",
                                                     "planet_angles_deg"]
    spec = sweep_spec(cfg["sweep"])
    assert spec["path"] == "ring_mesh.stiffness" and len(spec["values"]) == 40 and spec["log"]
    assert "# Monte Carlo mistuning study" in proc.stdout
    # `sweep` without --path runs the [sweep] table
    out = run("sweep", "gear.toml", "--out", "s.npz", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert "swept ring_mesh.stiffness over 40 values" in out.stdout


def test_a_missing_montecarlo_table_says_how_to_write_one(tmp_path):
    proc = run("modes", "--example", "eritenel-parker-2009", "--count", "1")
    assert proc.returncode == 0
    import planetmodes as pm

    pm.examples.eritenel_parker_2009(4).to_toml(tmp_path / "bare.toml")
    proc = run("montecarlo", "bare.toml", "--out", "x.npz", cwd=tmp_path)
    assert proc.returncode == 2
    assert "[[montecarlo.perturbations]]" in proc.stderr and "planetmodes example" in proc.stderr


def test_too_many_planets_on_the_command_line():
    proc = run("modes", "--example", "eritenel-parker-2009", "--planets", "12")
    assert proc.returncode == 2
    assert proc.stderr.startswith("planetmodes: error: planets: ")
    assert "at most 7" in proc.stderr and proc.stderr.count("\n") == 1


def test_structured_on_a_mistuned_gear_names_the_flag(tmp_path):
    import planetmodes as pm

    cfg = pm.examples.eritenel_parker_2009_config(4)
    cfg["planet_overrides"] = [{"planet": 2, "mass": 0.25}]
    pm.PlanetaryGear.from_dict(cfg).to_toml(tmp_path / "m.toml")
    proc = run("modes", "m.toml", "--method", "structured", cwd=tmp_path)
    assert proc.returncode == 2
    assert "--method full" in proc.stderr and 'method="full"' not in proc.stderr


def test_study_commands_write_csv_and_json_tables(tmp_path):
    proc = run("example", "eritenel-parker-2009")
    (tmp_path / "gear.toml").write_text(proc.stdout)
    mc = run("montecarlo", "gear.toml", "--samples", "64", "--out", "mc.npz", "--format", "csv",
             cwd=tmp_path)
    assert mc.returncode == 0, mc.stderr
    rows = list(csv.DictReader(io.StringIO(mc.stdout)))
    assert len(rows) == 42 and rows[0]["mode"] == "1" and "mean_hz" in rows[0]
    assert "samples accepted" in mc.stderr and "wrote mc.npz" in mc.stderr
    samples = run("export", "mc.npz", "--table", "samples", cwd=tmp_path)
    rows = list(csv.DictReader(io.StringIO(samples.stdout)))
    assert len(rows) == 64 * 42 and set(rows[0]) == {"sample_index", "mode", "frequency_hz", "type",
                                                     "purity", "mac"}
    sw = run("sweep", "gear.toml", "--path", "sun_mesh.stiffness + ring_mesh.stiffness", "--values",
             "0.9", "1.1", "3", "--relative", "--out", "sw.npz", "--format", "json", cwd=tmp_path)
    assert sw.returncode == 0, sw.stderr
    doc = json.loads(sw.stdout)
    assert len(doc) == 3 * 42 and doc[0]["point"] == 1
    assert doc[0]["sun_mesh.stiffness + ring_mesh.stiffness (factor)"] == 0.9
    bad = run("export", "sw.npz", "--table", "summary", cwd=tmp_path)
    assert bad.returncode == 2 and "points, veering" in bad.stderr


def test_sweep_values_as_quantities(tmp_path):
    proc = run("sweep", "--example", "eritenel-parker-2009", "--path", "ring_mesh.stiffness",
               "--values", "5 kN/um", "50 kN/um", "3", "--out", tmp_path / "q.npz")
    assert proc.returncode == 0, proc.stderr
    assert "from 5e+09 to 5e+10" in proc.stdout
    proc = run("sweep", "--example", "eritenel-parker-2009", "--path", "ring_mesh.stiffness",
               "--values", "5 mm", "50 mm", "3", "--out", tmp_path / "q.npz")
    assert proc.returncode == 2 and "translational stiffness" in proc.stderr


def test_mode_shapes_as_csv_and_json():
    proc = run("modes", "--example", "eritenel-parker-2009", "--format", "csv", "--shapes", "--count", "2")
    rows = list(csv.DictReader(io.StringIO(proc.stdout)))
    assert len(rows) == 2 * 42 and rows[0]["dof"] == "sun.phi" and rows[-1]["mode"] == "2"
    proc = run("modes", "--example", "eritenel-parker-2009", "--format", "json", "--shapes", "--count", "1")
    doc = json.loads(proc.stdout)
    assert len(doc["modes"][0]["shape"]) == 42 and "mass-normalized" in doc["shape_units"]


def test_spectrum_max_hz_all(tmp_path):
    proc = run("plot-spectrum", "--example", "eritenel-parker-2009", "--max-hz", "all", "-o",
               tmp_path / "s.png")
    assert proc.returncode == 0, proc.stderr


def test_modes_table_digits():
    proc = run("modes", "--example", "eritenel-parker-2009", "--count", "2", "--digits", "3")
    assert proc.returncode == 0
    assert re.search(r"^\s+1\s+953\s+R-A", proc.stdout, flags=re.M)
