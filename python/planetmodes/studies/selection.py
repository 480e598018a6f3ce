"""Which modes a study classifies and tracks: `modes=` K or `max_frequency_hz=` F.

`solve_batch` and `MonteCarlo` solve the eigenvalues of every mode of every sample; with
``modes=K`` the eigenvectors, types, purity and tracking of the K lowest only (inverse
iteration in the core, `rust/batch.rs`). ``max_frequency_hz=F`` is the same choice made
from the NOMINAL gear:

    K = the number of nominal modes (`gear.modes(method="fast")`) with frequency <= F Hz,
        raised to the end of the degenerate group of the last one (a pair split by F's
        round-off stays whole), and at least 1;

then the study runs exactly as with ``modes=K``, and its result records both (``modes`` K,
``max_frequency_hz`` F). The two together are an error naming both. A study with tracking
raises K once more to close a degenerate group of the tracking nominal (`closed`): its
arrays of classified and tracked quantities have ``K' >= K`` columns (the nominal modes
0..K'-1).
"""

from __future__ import annotations

from ..classify import degenerate_groups
from ..config import ConfigError, integer, number

__all__ = ["modes_arg", "max_frequency_arg", "check_choice", "select_modes", "modes_up_to", "closed"]


def modes_arg(modes, gear, name: str = "modes") -> int | None:
    """None, or an integer in [1, gear.n_free]; ConfigError naming `name` otherwise."""
    if modes is None:
        return None
    return integer(modes, name, 1, gear.n_free)


def max_frequency_arg(value, name: str = "max_frequency_hz") -> float | None:
    """None, or a finite frequency > 0 Hz; ConfigError naming `name` with the value otherwise."""
    if value is None:
        return None
    return number(value, name, "positive")


def closed(eigenvalues, rtol: float, k: int) -> int:
    """`k` raised to the end of the degenerate group (`classify.degenerate_groups` of
    ascending `eigenvalues` at `rtol`) that holds mode k-1; the core's `Nominal::closed`."""
    for g in degenerate_groups(eigenvalues, rtol):
        if min(g) < k <= max(g):
            return max(g) + 1
    return k


def modes_up_to(gear, max_frequency_hz: float) -> int:
    """K of `max_frequency_hz` (the rule of the module doc) on the nominal `gear`."""
    nominal = gear.modes(method="fast")
    k = max(1, int((nominal.frequencies_hz <= max_frequency_hz).sum()))
    return closed(nominal.eigenvalues, nominal.rtol, k)


def check_choice(gear, modes, max_frequency_hz, prefix: str = "") -> tuple[int | None, float | None]:
    """(K or None, F or None): a study's `modes` and `max_frequency_hz` arguments checked
    (field names with `prefix`, "montecarlo." in a study file), not resolved; ConfigError
    for a bad value or both given."""
    modes = modes_arg(modes, gear, prefix + "modes")
    f = max_frequency_arg(max_frequency_hz, prefix + "max_frequency_hz")
    if f is not None and modes is not None:
        raise ConfigError(f"{prefix}max_frequency_hz", f"cannot be given with {prefix}modes (= {modes}): "
                          "give one of them (max_frequency_hz chooses modes from the nominal gear)", f)
    return modes, f


def select_modes(gear, modes, max_frequency_hz, prefix: str = "") -> tuple[int | None, float | None]:
    """(K or None, F or None) of a study's `modes` and `max_frequency_hz` (`check_choice`),
    K chosen from F by the rule of the module doc."""
    modes, f = check_choice(gear, modes, max_frequency_hz, prefix)
    return (modes, None) if f is None else (modes_up_to(gear, f), f)
