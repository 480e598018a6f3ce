"""Resume of a study with a store: a run killed (SIGKILL) or interrupted (SIGINT, Ctrl-C) in
another process leaves its complete chunks; the rerun finishes a store identical to an
uninterrupted run's."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import planetmodes as pm
from planetmodes.studies import store as stores
from test_store import assert_same_store

zarr = pytest.importorskip("zarr")

STUDY = textwrap.dedent("""
    import planetmodes as pm

    def study():
        gear = pm.examples.eritenel_parker_2009(4)
        return pm.MonteCarlo(gear, [pm.Normal("sun_mesh.stiffness", rel_std=0.05, per_planet=True),
                                    pm.Normal("ring_mesh.stiffness@2", rel_std=0.5)],
                             samples=2400, seed=11, chunk_size=200)
""")

CHILD = STUDY + textwrap.dedent("""
    import sys, time
    from planetmodes.studies import store

    write = store.write_chunk
    def slow_write(*args):           # a slow study: a chunk every 0.25 s
        write(*args)
        time.sleep(0.25)
    store.write_chunk = slow_write
    study().run(store=sys.argv[1], threads=1, progress=False)
    print("finished")
""")


def _study():
    ns = {}
    exec(STUDY, ns)
    return ns["study"]()


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    path = tmp_path_factory.mktemp("ref") / "ref.zarr"
    _study().run(store=path, progress=False)
    return path


def _complete(path) -> int:
    try:
        return int(stores.complete_chunks(zarr.open_group(str(path), mode="r")).sum())
    except Exception:
        return 0


def _start_and_stop(path, sig, tmp_path):
    script = tmp_path / "child.py"
    script.write_text(CHILD)
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    proc = subprocess.Popen([sys.executable, str(script), str(path)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.monotonic() + 120
    while _complete(path) < 3:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the child wrote no chunks"
        time.sleep(0.02)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=60)
    return proc.returncode, out, err


def test_a_killed_run_resumes_to_the_same_store(reference, tmp_path):
    path = tmp_path / "killed.zarr"
    code, out, _ = _start_and_stop(path, signal.SIGKILL, tmp_path)
    assert code == -signal.SIGKILL and "finished" not in out
    part = pm.MonteCarloResult.open(path)
    assert not part.complete and 3 <= part.done.sum() < len(part.done)
    res = _study().run(store=path, progress=False)
    assert res.complete
    assert_same_store(path, reference)


def test_ctrl_c_leaves_a_valid_partial_store_and_says_how_to_resume(reference, tmp_path):
    path = tmp_path / "interrupted.zarr"
    code, out, err = _start_and_stop(path, signal.SIGINT, tmp_path)
    assert code != 0 and "finished" not in out
    assert "KeyboardInterrupt" in err and "again to resume" in err and str(path) in err
    part = pm.MonteCarloResult.open(path)
    assert not part.complete and part.samples_done == 200 * int(part.done.sum()) > 0
    # the partial store is readable: its complete chunks are those of the full run
    rows = part.load()
    full = pm.MonteCarloResult.open(reference).load()
    keep = np.isin(full.sample_index, rows.sample_index)
    assert np.array_equal(rows.eigenvalues, full.eigenvalues[keep])
    assert part.summary()[0]["samples"] == rows.accepted
    _study().run(store=path, progress=False)
    assert_same_store(path, reference)
