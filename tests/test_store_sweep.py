"""Sweeps written to stores as they run (`pm.sweep(..., store=)`, studies.sweep_store) and
Campbell diagrams in stores (`CampbellResult.save` / `.load`, `pm.campbell(..., store=)`):
the stored result equals the in-memory one, does not depend on the chunk size, resumes to
an identical store, refuses another sweep's store naming the difference, and a partial
store is valid and says how to finish it."""

import json
import os

import numpy as np
import pytest

import planetmodes as pm
from planetmodes.cli import main
from planetmodes.config import dumps_toml
from planetmodes.studies import sweep_store
from child_process import start_and_stop

P4 = pm.examples.eritenel_parker_2009_config(4)
GEAR = pm.PlanetaryGear.from_dict(P4)
VALUES = np.linspace(2e8, 8e8, 23)
ARRAYS = ("values", "eigenvalues", "order", "types", "purity", "solver_path", "error_bound")
SPEED_ARRAYS = ARRAYS + ("growth_rates", "stable", "spin_path")
TEETH = {"sun": 30, "ring": 70, "planet": 20}


def assert_same(a, b, names=ARRAYS):
    for k in names:
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k), err_msg=k)
    assert a.veering == b.veering and a.paths == b.paths and tuple(a.shape) == tuple(b.shape)
    assert type(a) is type(b)


def store_content(path) -> dict:
    """Every array of a store and its attributes (to compare two stores)."""
    import zarr

    g = zarr.open_group(str(path), mode="r")
    out = {"attrs": json.dumps(dict(g.attrs), sort_keys=True)}
    for name in g.array_keys():
        out[name] = np.asarray(g[name][...])
    return out


def assert_same_store(p, q):
    a, b = store_content(p), store_content(q)
    assert sorted(a) == sorted(b)
    for k in a:
        if k == "attrs":
            assert a[k] == b[k]
        else:
            np.testing.assert_array_equal(a[k], b[k], err_msg=k)


@pytest.mark.parametrize("chunk", [1, 4, 7, 23, 50])
def test_a_stored_sweep_equals_the_in_memory_one_at_every_chunk_size(tmp_path, chunk):
    """Chunk-size independence: tracking (a chain from point to point) carries its state
    across chunks, so order, tracked types and veering events are the in-memory ones."""
    ref = pm.sweep(GEAR, "sun_mesh.stiffness", VALUES)
    got = pm.sweep(GEAR, "sun_mesh.stiffness", VALUES, store=tmp_path / "s.zarr", chunk_size=chunk)
    assert_same(ref, got)
    assert_same(ref, pm.SweepResult.open(tmp_path / "s.zarr"))
    assert ref.veering, "the sweep crosses modes: the tracking is exercised"
    assert not np.array_equal(ref.order, np.tile(np.arange(ref.order.shape[1]), (len(VALUES), 1)))


def test_a_stored_grid_sweep_tracks_across_rows_and_chunks(tmp_path):
    values = [np.linspace(2e8, 8e8, 5), np.linspace(0.5, 1.5, 4)]
    paths = ["sun_mesh.stiffness", "planet.mass"]
    ref = pm.sweep(GEAR, paths, values, relative=[False, True])
    for chunk in (3, 6):   # chunk ends inside rows: the first point of a row comes from the state
        got = pm.sweep(GEAR, paths, values, relative=[False, True], store=tmp_path / f"g{chunk}.zarr",
                       chunk_size=chunk)
        assert_same(ref, got)


def test_a_stored_sweep_at_speed_equals_the_in_memory_one(tmp_path):
    op = pm.OperatingPoint("ring", "carrier", 0.0)
    speeds = np.linspace(0.0, 4000.0, 9)
    ref = pm.sweep(GEAR, "operating.speed_rpm", speeds, operating=op)
    for chunk in (2, 9):
        got = pm.sweep(GEAR, "operating.speed_rpm", speeds, operating=op, store=tmp_path / f"v{chunk}.zarr",
                       chunk_size=chunk)
        assert_same(ref, got, SPEED_ARRAYS)
        assert_same(ref, pm.SweepResult.load(tmp_path / f"v{chunk}.zarr"), SPEED_ARRAYS)


@pytest.mark.parametrize("at_speed", [False, True])
def test_a_new_store_holds_every_tracking_array_before_its_first_chunk(tmp_path, monkeypatch, at_speed):
    # interrupted before any chunk is written: the layout is complete, and the resume fills it
    kw = {"operating": pm.OperatingPoint("ring", "carrier", 0.0)} if at_speed else {}
    path, values = ("operating.speed_rpm", np.linspace(0.0, 4000.0, 5)) if at_speed else ("sun_mesh.stiffness", VALUES)
    real = sweep_store._save_state
    monkeypatch.setattr(sweep_store, "_save_state", lambda *a: (_ for _ in ()).throw(KeyboardInterrupt))
    with pytest.raises(KeyboardInterrupt):
        pm.sweep(GEAR, path, values, store=tmp_path / "s.zarr", chunk_size=2, **kw)
    import zarr

    run = zarr.open_group(str(tmp_path / "s.zarr"), mode="r")["run"]
    ref = pm.sweep(GEAR, path, values, **kw)
    chunks, n, modes = -(-len(values) // 2), GEAR.n_dof, ref.eigenvalues.shape[1]
    width = 2 * modes if at_speed else modes
    assert run["track_shapes"].shape == (chunks, 2, n, width)
    assert ("track_omega" in run) == at_speed
    if at_speed:
        assert run["track_omega"].shape == (chunks, 2, modes)
    monkeypatch.setattr(sweep_store, "_save_state", real)
    got = pm.sweep(GEAR, path, values, store=tmp_path / "s.zarr", chunk_size=2, **kw)
    np.testing.assert_array_equal(got.order, ref.order)
    np.testing.assert_array_equal(got.eigenvalues, ref.eigenvalues)


def _interrupt_after(monkeypatch, chunks: int):
    """Ctrl-C after `chunks` chunks are written (in the middle of the next one's rows)."""
    real = sweep_store._save_state
    count = {"n": 0}

    def save_state(r, k, state, complex_shapes):
        if count["n"] == chunks:
            raise KeyboardInterrupt
        count["n"] += 1
        real(r, k, state, complex_shapes)

    monkeypatch.setattr(sweep_store, "_save_state", save_state)


def test_ctrl_c_leaves_a_valid_partial_store_that_resumes_to_an_identical_store(tmp_path, monkeypatch, capsys):
    whole = tmp_path / "whole.zarr"
    pm.sweep(GEAR, "sun_mesh.stiffness", VALUES, store=whole, chunk_size=5)
    part = tmp_path / "part.zarr"
    _interrupt_after(monkeypatch, 2)
    with pytest.raises(KeyboardInterrupt, match="2 of 5 chunks are complete"):
        pm.sweep(GEAR, "sun_mesh.stiffness", VALUES, store=part, chunk_size=5)
    assert "again to resume" in capsys.readouterr().err
    # the partial store is valid: loading it says how to finish it, never another error
    with pytest.raises(pm.ConfigError, match="not complete: run the same study"):
        pm.SweepResult.load(part)
    monkeypatch.undo()
    calls = []
    real = sweep_store._save_state
    monkeypatch.setattr(sweep_store, "_save_state", lambda r, k, *a: (calls.append(k), real(r, k, *a)))
    got = pm.sweep(GEAR, "sun_mesh.stiffness", VALUES, store=part, chunk_size=5)
    assert calls == [2, 3, 4], "the complete chunks are kept"
    assert_same(pm.SweepResult.load(whole), got)
    assert_same_store(whole, part)


def test_a_chunk_whose_flag_was_not_written_is_solved_again(tmp_path, monkeypatch):
    """A kill after a chunk's rows and state but before its flag: the chunk is redone from
    the previous chunk's state, the store ends identical."""
    import zarr

    whole = tmp_path / "whole.zarr"
    pm.sweep(GEAR, "sun_mesh.stiffness", VALUES, store=whole, chunk_size=6)
    part = tmp_path / "part.zarr"
    _interrupt_after(monkeypatch, 3)
    with pytest.raises(KeyboardInterrupt):
        pm.sweep(GEAR, "sun_mesh.stiffness", VALUES, store=part, chunk_size=6)
    monkeypatch.undo()
    g = zarr.open_group(str(part), mode="r+")
    g["run"]["chunk_done"][2] = 0      # chunk 2 written, its flag lost
    g["run"]["eigenvalues"][12:18] = 0.0
    pm.sweep(GEAR, "sun_mesh.stiffness", VALUES, store=part, chunk_size=6)
    assert_same_store(whole, part)


def test_rerunning_a_complete_store_reads_it(tmp_path, monkeypatch):
    path = tmp_path / "s.zarr"
    ref = pm.sweep(GEAR, "sun_mesh.stiffness", VALUES, store=path, chunk_size=8)
    monkeypatch.setattr(sweep_store, "_save_state", lambda *a: pytest.fail("nothing to solve"))
    assert_same(ref, pm.sweep(GEAR, "sun_mesh.stiffness", VALUES, store=path, chunk_size=8))


@pytest.mark.parametrize("change, field", [
    (dict(values=np.linspace(2e8, 8e8, 24)), "axes[0] (length)"),
    (dict(values=np.linspace(2e8, 9e8, 23)), "axes[0][1]"),
    (dict(path="ring_mesh.stiffness"), "paths[0]"),
    (dict(chunk_size=4), "chunk_size"),
    (dict(rtol=1e-4), "rtol"),
    (dict(gear=pm.examples.eritenel_parker_2009_config(3)), "config.planets"),
])
def test_a_store_of_another_sweep_is_refused_naming_the_difference(tmp_path, change, field):
    path = tmp_path / "s.zarr"
    pm.sweep(GEAR, "sun_mesh.stiffness", VALUES, store=path, chunk_size=8)
    args = {"gear": GEAR, "path": "sun_mesh.stiffness", "values": VALUES, "chunk_size": 8, **change}
    with pytest.raises(pm.ConfigError) as err:
        pm.sweep(args.pop("gear"), args.pop("path"), args.pop("values"), store=path, **args)
    assert err.value.path == str(path) and f"{field} is" in str(err.value) and "another sweep" in str(err.value)


def test_a_foreign_store_is_refused(tmp_path):
    import zarr

    foreign = tmp_path / "foreign.zarr"
    g = zarr.open_group(str(foreign), mode="w")
    g.create_array("x", data=np.arange(3))
    g.attrs["something"] = 1
    with pytest.raises(pm.ConfigError, match="not a planetmodes sweep store"):
        pm.sweep(GEAR, "sun_mesh.stiffness", VALUES, store=foreign)
    saved = tmp_path / "saved.zarr"
    pm.sweep(GEAR, "sun_mesh.stiffness", VALUES).save(saved)
    with pytest.raises(pm.ConfigError, match="a saved sweep result"):
        pm.sweep(GEAR, "sun_mesh.stiffness", VALUES, store=saved)
    with pytest.raises(pm.ConfigError, match="chunk_size"):
        pm.sweep(GEAR, "sun_mesh.stiffness", VALUES, store=tmp_path / "x.zarr", chunk_size=0)


def test_a_point_that_does_not_solve_keeps_the_complete_chunks(tmp_path):
    path = tmp_path / "s.zarr"
    values = np.concatenate([VALUES[:10], [-1.0]])
    with pytest.raises(pm.ConfigError, match=r"values\[10\]"):
        pm.sweep(GEAR, "sun_mesh.stiffness", values, store=path, chunk_size=4)
    import zarr

    assert zarr.open_group(str(path), mode="r")["run"]["chunk_done"][:].tolist() == [1, 1, 0]


def test_the_command_line_writes_a_sweep_store_as_it_runs(tmp_path, capsys):
    cfg = tmp_path / "g.toml"
    cfg.write_text(dumps_toml(P4))
    out = tmp_path / "s.zarr"
    args = ["sweep", str(cfg), "--path", "sun_mesh.stiffness", "--values", "2e8", "8e8", "7", "--out", str(out)]
    assert main(args) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    res = pm.SweepResult.open(out)
    assert res.eigenvalues.shape[0] == 7
    assert main(args) == 0    # the same sweep again: the complete store is read


# ---- Campbell diagrams ---------------------------------------------------------------------
def _campbell_gear():
    cfg = pm.examples.eritenel_parker_2009(planets=4).to_dict()
    cfg["teeth"] = TEETH
    return pm.PlanetaryGear.from_dict(cfg)


def test_a_campbell_diagram_round_trips_through_a_store(tmp_path):
    path = tmp_path / "c.zarr"
    ref = pm.campbell(_campbell_gear(), np.linspace(0.0, 6000.0, 13), store=path)
    assert ref.crossings, "order lines cross modes: the crossings are exercised"
    got = pm.CampbellResult.load(path)
    for k in ("speeds_rpm", "frequencies_hz", "growth_rates", "mac", "mesh_frequency_hz"):
        np.testing.assert_array_equal(getattr(ref, k), getattr(got, k), err_msg=k)
    assert (ref.types == got.types).all() and (ref.whirl == got.whirl).all()
    assert set(ref.whirl.ravel()) - {None} and set(ref.types.ravel())
    assert ref.crossings == got.crossings and ref.instabilities == got.instabilities
    np.testing.assert_array_equal(ref.order_lines_hz(), got.order_lines_hz())
    assert got.harmonics == ref.harmonics and got.operating.to_dict() == ref.operating.to_dict()
    assert got.gear.to_dict() == ref.gear.to_dict()
    assert got.records("modes") == ref.records("modes")
    again = pm.CampbellResult.open(path)
    assert again.crossings == ref.crossings


def test_a_campbell_diagram_without_teeth_and_wrong_paths(tmp_path):
    ref = pm.campbell(GEAR, [0.0, 3000.0])
    ref.save(tmp_path / "c.zarr")
    got = pm.CampbellResult.load(tmp_path / "c.zarr")
    assert got.mesh_frequency_hz is None and got.crossings == []
    with pytest.raises(pm.ConfigError, match="zarr store"):
        ref.save(tmp_path / "c.npz")
    with pytest.raises(pm.ConfigError, match="not a campbell result store"):
        pm.CampbellResult.load(pm.sweep(GEAR, "sun_mesh.stiffness", VALUES[:3]).save(tmp_path / "s.zarr"))
    with pytest.raises(pm.ConfigError, match="not a sweep result store"):
        pm.SweepResult.load(tmp_path / "c.zarr")


def test_loading_a_campbell_store_builds_its_gear_once(tmp_path, monkeypatch):
    # the check of the stored config builds the gear; load takes that one
    ref = pm.campbell(GEAR, [0.0, 3000.0])
    ref.save(tmp_path / "c.zarr")
    built = []
    real = pm.PlanetaryGear.__init__

    def counting(self, config):
        built.append(config)
        real(self, config)

    monkeypatch.setattr(pm.PlanetaryGear, "__init__", counting)
    got = pm.CampbellResult.load(tmp_path / "c.zarr")
    assert len(built) == 1
    assert got.gear == GEAR


def test_the_command_line_saves_a_campbell_store(tmp_path, capsys):
    cfg = tmp_path / "g.toml"
    cfg.write_text(dumps_toml(P4))
    out = tmp_path / "c.zarr"
    assert main(["campbell", str(cfg), "--max-rpm", "3000", "--points", "4", "--out", str(out)]) == 0
    assert pm.CampbellResult.load(out).frequencies_hz.shape[0] == 4
    assert main(["campbell", str(cfg), "--max-rpm", "3000", "--points", "4", "--out", str(tmp_path / "c.npz")]) == 2
    assert "--out" in capsys.readouterr().err
    assert os.path.isdir(out)


CHILD = """
import sys, time
import numpy as np
import planetmodes as pm
from planetmodes.studies import sweep_store

save = sweep_store._save_state
def slow_save(*args):           # a slow sweep: a chunk every 0.25 s
    save(*args)
    time.sleep(0.25)
sweep_store._save_state = slow_save
gear = pm.examples.eritenel_parker_2009(4)
pm.sweep(gear, "sun_mesh.stiffness", np.linspace(2e8, 8e8, 23), store=sys.argv[1], chunk_size=2, threads=1)
print("finished")
"""


def _chunks_done(path) -> int:
    import zarr

    try:
        return int(np.sum(zarr.open_group(str(path), mode="r")["run"]["chunk_done"][:]))
    except Exception:
        return 0


@pytest.mark.parametrize("sig", ["SIGKILL", "SIGINT"])
def test_a_sweep_killed_in_another_process_resumes_to_the_same_store(tmp_path, sig):
    import signal

    whole = tmp_path / "whole.zarr"
    pm.sweep(GEAR, "sun_mesh.stiffness", VALUES, store=whole, chunk_size=2)
    path = tmp_path / "killed.zarr"
    code, out, err = start_and_stop(CHILD, path, _chunks_done, 3, getattr(signal, sig), tmp_path)
    assert code != 0 and "finished" not in out
    if sig == "SIGINT":
        assert "again to resume" in err and str(path) in err
    with pytest.raises(pm.ConfigError, match="not complete"):
        pm.SweepResult.load(path)
    pm.sweep(GEAR, "sun_mesh.stiffness", VALUES, store=path, chunk_size=2)
    assert_same_store(whole, path)
