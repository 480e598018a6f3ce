"""A study run in a child process and stopped by a signal mid-run: the shared harness of
the resume tests (Monte Carlo stores, stores of the lowest modes, sweep stores)."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import time

#: Appended to a script that defines `study()`: runs it into the store named by argv[1],
#: a chunk every 0.25 s (slow enough to be stopped mid-run), then prints "finished".
SLOW_STUDY_RUN = textwrap.dedent("""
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


def start_and_stop(script: str, path, chunks_done, chunks: int, sig, tmp_path) -> tuple[int, str, str]:
    """Runs `script` (Python text; argv[1] = `path`) in a child process, waits until
    `chunks_done(path)` reaches `chunks` (at most 120 s), sends `sig` (again every 0.5 s
    until the child stops) and returns the child's (returncode, stdout, stderr)."""
    child = tmp_path / "child.py"
    child.write_text(script)
    proc = subprocess.Popen([sys.executable, str(child), str(path)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=dict(os.environ, OPENBLAS_NUM_THREADS="1"))
    deadline = time.monotonic() + 120
    while chunks_done(path) < chunks:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the child wrote no chunks"
        time.sleep(0.02)
    # a signal handled while the child runs a finalizer is swallowed there ("Exception
    # ignored in ..."), so an interrupt is sent again every 0.5 s until the child stops
    deadline = time.monotonic() + 60
    while True:
        proc.send_signal(sig)
        try:
            out, err = proc.communicate(timeout=0.5)
            break
        except subprocess.TimeoutExpired:
            assert time.monotonic() < deadline, "the child did not stop"
    return proc.returncode, out, err
