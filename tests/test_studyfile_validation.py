"""Saved study files that are corrupted, truncated, tampered with or foreign: every one is
one ConfigError naming the file (and the bad entry), and the CLI exits 2; pickled
content is refused, never unpickled; the content of a good file is checked entry by entry
(keys, shapes, dtypes, ranges) so that no NaN or negative eigenvalue reaches a plot."""

from __future__ import annotations

import io
import json
import os
import zipfile

import numpy as np
import pytest

import planetmodes as pm
from planetmodes.cli import main


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """(Monte Carlo file, sweep file) of the 4-planet example."""
    d = tmp_path_factory.mktemp("studies")
    gear = pm.examples.eritenel_parker_2009(4)
    study = pm.MonteCarlo(gear, [pm.Normal("sun_mesh.stiffness", rel_std=0.05, per_planet=True),
                                 pm.Normal("planet.mass", rel_std=2.0)], 24, seed=3)
    res = study.run(progress=False)
    assert res.rejected, "some samples must be rejected (negative masses)"
    mc = res.save(d / "mc.npz")
    sw = pm.sweep(gear, "ring_mesh.stiffness", np.linspace(1e10, 3e10, 6)).save(d / "sw.npz")
    return mc, sw


def contents(path):
    """(meta dict with "kind", {name: array}) of a saved study, read without checks."""
    with np.load(path, allow_pickle=False) as z:
        return json.loads(str(z["meta"])), {k: z[k] for k in z.files if k != "meta"}


def write(path, meta, arrays, meta_text=None):
    text = json.dumps(meta) if meta_text is None else meta_text
    np.savez_compressed(path, meta=np.array(text), **arrays)
    return path


def expect_bad(path, entry=None):
    """The file is refused by the loaders and by `plot-study` (exit 2), naming it."""
    loader = pm.MonteCarloResult.load if "mc" in path.name else pm.SweepResult.load
    with pytest.raises(pm.ConfigError) as err:
        loader(path)
    msg = str(err.value)
    assert msg.startswith(str(path)), msg
    if entry is not None:
        assert entry in msg, msg
    assert main(["plot-study", str(path), "-o", str(path.with_suffix(".png"))]) == 2
    return msg


def test_good_files_load(saved):
    mc, sw = saved
    assert pm.MonteCarloResult.load(mc).samples == 24
    assert pm.SweepResult.load(sw).shape == (6,)


# ---- tampered metadata --------------------------------------------------------------------

@pytest.mark.parametrize("change, entry", [
    (lambda m: m.update(extra=1), "metadata 'extra': unknown entry"),
    (lambda m: m.pop("seed"), "metadata 'seed': missing"),
    (lambda m: m.update(failures=5), "failures: must be a list"),
    (lambda m: m.update(failures=[[0, 1]]), "failures[0]: must be a [sample, message] pair"),
    (lambda m: m.update(nominal_types=m["nominal_types"][:-1]), "nominal_types: must have 42 entries"),
    (lambda m: m["nominal_types"].__setitem__(0, "wobble"), "nominal_types[0]"),
    (lambda m: m.update(samples=10**30), "samples: must be an integer"),
    (lambda m: m.update(seed=-1), "seed"),
    (lambda m: m.update(rejected={"eaten": 3}), "rejected['eaten']"),
    (lambda m: m.update(rejected={}), "accepted"),
    (lambda m: m.update(target_labels=["sun.mass"]), "target_labels: do not match"),
    (lambda m: m.update(parameter_names=[]), "parameter_names: do not match"),
    (lambda m: m["config"]["sun"].update(mass=-1.0), "config: sun.mass: must be > 0"),
    (lambda m: m.update(config=[]), "config: must be a table"),
    (lambda m: m["perturbations"][0].update(std="big"), "perturbations"),
    (lambda m: m.update(perturbations={}), "perturbations: must be a list"),
])
def test_tampered_montecarlo_metadata(saved, tmp_path, change, entry):
    meta, arrays = contents(saved[0])
    change(meta)
    expect_bad(write(tmp_path / "mc_bad.npz", meta, arrays), entry)


@pytest.mark.parametrize("change, entry", [
    (lambda m: m.update(veering="x"), "veering: must be a list"),
    (lambda m: m.update(veering=[{"kind": "veering"}]), "veering[0]"),
    (lambda m: m.update(shape=[7]), "must have shape"),
    (lambda m: m.update(shape=[2, 3]), "shape: must be a list of 1"),
    (lambda m: m.update(paths=["sun.colour"]), "paths[0]"),
    (lambda m: m.update(paths=[]), "paths: must hold one or two"),
    (lambda m: m.pop("config"), "metadata 'config': missing"),
    (lambda m: m.update(relative=["yes"]), "relative: must be a list of 1 booleans"),
])
def test_tampered_sweep_metadata(saved, tmp_path, change, entry):
    meta, arrays = contents(saved[1])
    change(meta)
    expect_bad(write(tmp_path / "sw_bad.npz", meta, arrays), entry)


def test_veering_events_are_checked_field_by_field(saved, tmp_path):
    meta, arrays = contents(saved[1])
    event = {"modes": [1, 2], "kind": "veering", "point": 2, "value": 2e10, "gap_hz": 1.0,
             "same_type": True, "groups": [[1], [2]]}
    for key, bad in (("modes", [1, 999]), ("kind", "x"), ("point", 7), ("value", float("nan")),
                     ("gap_hz", -1.0), ("same_type", "yes"), ("groups", [[1]])):
        meta["veering"] = [{**event, key: bad}]
        expect_bad(write(tmp_path / "sw_ev.npz", meta, arrays), f"veering[0].{key}")
    meta["veering"] = [event]
    assert pm.SweepResult.load(write(tmp_path / "sw_ok.npz", meta, arrays)).veering == [event]


def test_swapped_kinds_are_refused(saved, tmp_path):
    for path, other in ((saved[0], "sweep"), (saved[1], "montecarlo")):
        meta, arrays = contents(path)
        meta["kind"] = other
        name = "sw_swapped.npz" if other == "sweep" else "mc_swapped.npz"
        expect_bad(write(tmp_path / name, meta, arrays), "metadata")


def test_deeply_nested_metadata(saved, tmp_path):
    meta, arrays = contents(saved[0])
    text = json.dumps(meta)[:-1] + ', "deep": ' + "[" * 200000 + "]" * 200000 + "}"
    expect_bad(write(tmp_path / "mc_deep.npz", meta, arrays, meta_text=text), "nested")
    text = json.dumps(meta)[:-1] + ', "deep": ' + "[" * 100 + "]" * 100 + "}"
    expect_bad(write(tmp_path / "mc_deep2.npz", meta, arrays, meta_text=text), "nested")
    expect_bad(write(tmp_path / "mc_list.npz", meta, arrays, meta_text="[1, 2]"), "JSON object")
    expect_bad(write(tmp_path / "mc_json.npz", meta, arrays, meta_text="{not json"), "corrupted")


# ---- tampered arrays ----------------------------------------------------------------------

@pytest.mark.parametrize("change, entry", [
    (lambda a: a.update(eigenvalues=a["eigenvalues"][:, :5]), "eigenvalues: must have shape"),
    (lambda a: a["order"].__setitem__((0, 0), 999), "order: must hold integers in [0, 41]"),
    (lambda a: a["order"].__setitem__((0, 0), a["order"][0, 1]), "order[0]: must be a permutation"),
    (lambda a: a["eigenvalues"].__setitem__((1, 3), np.nan), "eigenvalues[1, 3]"),
    (lambda a: a["eigenvalues"].__setitem__((0, 0), -1.0), "eigenvalues[0, 0]: must be finite and >= 0"),
    (lambda a: a["eigenvalues"].__setitem__((0, 0), 1e30), "every row must be ascending"),
    (lambda a: a["purity"].__setitem__((0, 0), 1.5), "purity[0, 0]"),
    (lambda a: a["mac"].__setitem__((0, 1), np.inf), "mac[0, 1]"),
    (lambda a: a["types"].__setitem__((0, 0), 7), "types: must hold integers in [0, 2]"),
    (lambda a: a.update(types=a["types"].astype(float)), "types: must hold integers"),
    (lambda a: a.update(sample_index=a["sample_index"][::-1].copy()), "strictly increasing"),
    (lambda a: a.update(nominal_multiplicity=np.zeros(42, dtype=int)), "nominal_multiplicity"),
    (lambda a: a.pop("mac"), "array 'mac': missing"),
    (lambda a: a.update(extra=np.zeros(3)), "array 'extra': unknown entry"),
    (lambda a: a.update(parameters=a["parameters"].astype(str)), "parameters: must hold numbers"),
])
def test_tampered_montecarlo_arrays(saved, tmp_path, change, entry):
    meta, arrays = contents(saved[0])
    change(arrays)
    expect_bad(write(tmp_path / "mc_arr.npz", meta, arrays), entry)


# ---- corrupted, truncated, foreign and pickled files ---------------------------------------

def test_flipped_bytes_and_truncations(saved, tmp_path):
    raw = saved[0].read_bytes()
    rng = np.random.default_rng(0)
    positions = sorted(set(rng.integers(0, len(raw), 40).tolist()) | {0, 30, len(raw) // 2, len(raw) - 5})
    for k, pos in enumerate(positions):
        bad = bytearray(raw)
        bad[pos] ^= 0xFF
        path = tmp_path / f"mc_flip{k}.npz"
        path.write_bytes(bytes(bad))
        try:
            pm.MonteCarloResult.load(path)  # a flip inside unused bytes may leave a good file
        except pm.ConfigError as exc:
            assert str(exc).startswith(str(path))
    for k, cut in enumerate((0, 10, len(raw) // 3, len(raw) - 1)):
        path = tmp_path / f"mc_cut{k}.npz"
        path.write_bytes(raw[:cut])
        expect_bad(path)


def test_corrupted_compressed_data(saved, tmp_path):
    # overwrite the middle of a member's deflate stream, keeping the zip directory intact
    raw = bytearray(saved[0].read_bytes())
    with zipfile.ZipFile(saved[0]) as zf:
        info = zf.getinfo("eigenvalues.npy")
    start = info.header_offset + 30 + len(info.filename) + len(info.extra)
    raw[start + 40:start + 80] = b"\x00" * 40
    path = tmp_path / "mc_zlib.npz"
    path.write_bytes(bytes(raw))
    expect_bad(path, "corrupted")


@pytest.mark.parametrize("content", [b"", b"hello", b"\x89PNG\r\n\x1a\n" + b"\x00" * 64,
                                     b"PK\x03\x04" + b"\x00" * 100])
def test_foreign_files(tmp_path, content):
    path = tmp_path / "mc_foreign.npz"
    path.write_bytes(content)
    expect_bad(path, "not a saved planetmodes study")


def test_foreign_zips(tmp_path):
    path = tmp_path / "mc_zip.npz"
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("readme.txt", "hello")
    expect_bad(path, "unexpected entry 'readme.txt'")
    np.savez(path, a=np.zeros(3))
    expect_bad(path, "no metadata")


class _Trap:
    """Unpickling this writes a file: proof that a loader unpickled."""

    def __init__(self, flag):
        self.flag = flag

    def __reduce__(self):
        return (open, (self.flag, "w"))


def test_pickled_content_is_refused_never_unpickled(saved, tmp_path):
    meta, arrays = contents(saved[0])
    flag = str(tmp_path / "unpickled")
    arrays["eigenvalues"] = np.array([_Trap(flag)], dtype=object)
    path = tmp_path / "mc_pickle.npz"
    np.savez(path, meta=np.array(json.dumps(meta)), **arrays)
    expect_bad(path, "Python objects are never unpickled")
    meta_obj = np.array([_Trap(flag)], dtype=object)
    np.savez(path, meta=meta_obj, **{k: v for k, v in arrays.items() if k != "eigenvalues"})
    expect_bad(path)
    assert not os.path.exists(flag)


def test_a_lying_header_is_refused_before_allocating(saved, tmp_path):
    meta, arrays = contents(saved[0])
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": "<f8", "fortran_order": False,
                                               "shape": (10**12, 42)})
    blob = buf.getvalue() + arrays["eigenvalues"].tobytes()
    path = tmp_path / "mc_header.npz"
    np.savez_compressed(path, meta=np.array(json.dumps(meta)),
                        **{k: v for k, v in arrays.items() if k != "eigenvalues"})
    with zipfile.ZipFile(path, "a") as zf:
        zf.writestr("eigenvalues.npy", blob)
    expect_bad(path, "declares shape (1000000000000, 42), larger than its data")
