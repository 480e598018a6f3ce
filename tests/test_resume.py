"""Resume of a study with a store: a run killed (SIGKILL) or interrupted (SIGINT, Ctrl-C) in
another process leaves its complete chunks; the rerun finishes a store identical to an
uninterrupted run's."""

import signal
import textwrap

import numpy as np
import pytest

import planetmodes as pm
from child_process import SLOW_STUDY_RUN, start_and_stop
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

CHILD = STUDY + SLOW_STUDY_RUN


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
    return start_and_stop(CHILD, path, _complete, 3, sig, tmp_path)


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
