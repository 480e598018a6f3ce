"""Re-exec a benchmark script with one BLAS thread and without the machine's OpenBLAS
kernel overrides, before numpy is imported (a fair, single-core numpy baseline)."""

import os
import sys

OVERRIDES = ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")


def single_threaded_blas() -> None:
    """Restart the running script with OPENBLAS_NUM_THREADS=1 and OVERRIDES unset (once);
    PM_COMPARE_UNSET records which overrides were removed."""
    if all(os.environ.get(k) is None for k in OVERRIDES) and os.environ.get("OPENBLAS_NUM_THREADS") == "1":
        return
    env = {k: v for k, v in os.environ.items() if k not in OVERRIDES}
    env["OPENBLAS_NUM_THREADS"] = "1"
    env["PM_COMPARE_UNSET"] = ",".join(k for k in OVERRIDES if k in os.environ)
    os.execve(sys.executable, [sys.executable] + sys.argv, env)
