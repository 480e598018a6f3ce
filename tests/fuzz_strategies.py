"""Hypothesis strategies and mutators of the fuzzer (tests/test_fuzz.py): hostile values,
mutated configs, TOML text, perturbation tables, batch arguments, CLI argument lists and
study files.

Budget: `EXAMPLES` examples per fuzz test, 1/10 of it under `make test` (deterministic,
`derandomize`) and all of it, random, under `make fuzz` (environment variable
``PLANETMODES_FUZZ=N``, N examples per test). Every example runs under `bounded`, an
interval timer that turns a hang into a failure.
"""

from __future__ import annotations

import contextlib
import copy
import math
import os
import signal

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

FUZZ = int(os.environ.get("PLANETMODES_FUZZ", "0") or 0)
"""Examples per fuzz test under `make fuzz` (0: the quick, deterministic run of `make test`)."""
HANG_SECONDS = 120.0
"""An example that runs longer than this counts as a hang."""


def fuzz_settings(quick: int):
    """Settings of a fuzz test: `quick` examples, deterministic, or `FUZZ` random ones."""
    return settings(max_examples=FUZZ or quick, derandomize=not FUZZ, deadline=None,
                    database=None if not FUZZ else settings.default.database,
                    suppress_health_check=list(HealthCheck), print_blob=bool(FUZZ))


class Hang(BaseException):
    """Raised by `bounded` when an example takes too long (a BaseException, so that no
    `except Exception` in the code under test can swallow it)."""


@contextlib.contextmanager
def bounded(seconds: float = HANG_SECONDS):
    """Fail with `Hang` after `seconds` (SIGALRM; the Rust batch checks signals while it runs)."""
    if not hasattr(signal, "setitimer"):
        yield
        return

    def on_alarm(signum, frame):
        raise Hang(f"no result after {seconds} s: a hang")

    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


# ---- hostile values ----------------------------------------------------------------------

EDGE_FLOATS = [0.0, -0.0, 5e-324, 1e-308, 1e-300, 1e-13, 1e-12, 1e-6, 1.0, 1e3, 1e12, 1.0001e12,
               1e20, 1.0000001e20, 1e300, 1.7976931348623157e308, -1.0, -1e-12, -1e308,
               math.nan, math.inf, -math.inf, 359.999999999, 720.0, 720.0000001, 90.0, -90.0]
EDGE_INTS = [0, -1, 1, 2, 3, 256, 257, 2**31, 2**63, 2**64, 10**30, -(10**30)]
ODD_TEXT = ["", " ", "1.0", "true", "false", "no", "nan", "1e400", "\udc80", "é", "١", "²",
            "sun.mass", "\n", "\x00", "a" * 200]

hostile = st.one_of(
    st.none(), st.booleans(),
    st.sampled_from(EDGE_INTS), st.integers(-(2**70), 2**70),
    st.sampled_from(EDGE_FLOATS), st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(ODD_TEXT), st.text(max_size=6),
    st.just([]), st.just({}), st.lists(st.sampled_from(EDGE_FLOATS), max_size=3),
    st.dictionaries(st.sampled_from(["x", "mass", "planet", "path", ""]), st.sampled_from(EDGE_FLOATS),
                    max_size=2),
)
"""Any value a user or a broken tool could put in a config field."""

key_names = st.one_of(st.sampled_from(["extra", "mass", "planet", "bearings", "stiffness", "name",
                                       "Mass", "mass ", "", "\udc80", "é", "montecarlo"]),
                      st.text(max_size=6))


# ---- mutated configs ---------------------------------------------------------------------

def nodes(value, prefix=()):
    """Every (path, node) of nested dicts and lists, the root first."""
    out = [(prefix, value)]
    if isinstance(value, dict):
        for k, v in value.items():
            out += nodes(v, prefix + (k,))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            out += nodes(v, prefix + (i,))
    return out


def _parent(root, path):
    node = root
    for k in path[:-1]:
        node = node[k]
    return node


@st.composite
def mutated(draw, base: dict, max_ops: int = 3) -> dict:
    """`base` with 1..max_ops mutations: a node set to a hostile value, a key deleted, an
    extra key added to a table, a list emptied or given junk, planets changed."""
    d = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, max_ops))):
        path, node = draw(st.sampled_from(nodes(d)))
        op = draw(st.sampled_from(["set", "set", "set", "delete", "add", "list", "planets"]))
        if op == "planets" and isinstance(d, dict):
            d["planets"] = draw(st.one_of(st.integers(1, 8), st.sampled_from(EDGE_INTS), hostile))
        elif op == "add" and isinstance(node, dict):
            node[draw(key_names)] = draw(hostile)
        elif op == "list" and isinstance(node, list):
            if draw(st.booleans()):
                node.clear()
            else:
                node.append(draw(hostile))
        elif op == "delete" and path and isinstance(_parent(d, path), dict):
            del _parent(d, path)[path[-1]]
        elif path:
            _parent(d, path)[path[-1]] = draw(hostile)
    return d


@st.composite
def text_mutations(draw, text: str) -> str:
    """TOML text with 1..3 edits: a slice deleted or duplicated, text inserted, a digit or
    a character replaced, lines swapped, the end cut off."""
    for _ in range(draw(st.integers(1, 3))):
        n = len(text)
        i = draw(st.integers(0, max(0, n - 1)))
        j = draw(st.integers(i, min(n, i + 40)))
        op = draw(st.sampled_from(["delete", "duplicate", "insert", "replace", "swap", "cut"]))
        if op == "delete":
            text = text[:i] + text[j:]
        elif op == "duplicate":
            text = text[:j] + text[i:j] + text[j:]
        elif op == "insert":
            junk = draw(st.one_of(st.sampled_from(["=", "[", "]]", "[[x]]", '"', "\n", "#", "nan", "1e999",
                                                   "99999999999999999999", "\udc80", "é", "{", "}",
                                                   "\nplanets = 2\n", "[sun]\n", ",", "'''"]),
                                  st.text(max_size=5)))
            text = text[:i] + junk + text[i:]
        elif op == "replace" and n:
            text = text[:i] + draw(st.sampled_from("0123456789.-+e_ =[]\"x")) + text[i + 1:]
        elif op == "swap":
            lines = text.split("\n")
            a, b = draw(st.integers(0, len(lines) - 1)), draw(st.integers(0, len(lines) - 1))
            lines[a], lines[b] = lines[b], lines[a]
            text = "\n".join(lines)
        elif op == "cut":
            text = text[:i]
    return text


# ---- study definitions, batch arguments ---------------------------------------------------

PATHS = ["sun.mass", "ring.polar_inertia", "carrier.bearings[0].tilt", "planet.mass", "planet.mass@2",
         "planet.bearings[1].radial@1", "sun_mesh.stiffness", "sun_mesh.stiffness@3",
         "ring_mesh.tilt_stiffness", "ring_mesh.stiffness_center@4", "planet_angles_deg@2",
         "planet_angles_deg", "helix_angle_deg", "sun_pressure_angle_deg"]
BAD_PATHS = ["sun.colour", "sun.mass\n", "sun.bearings[01].radial", "sun.bearings[9].radial",
             "planet.mass@0", "planet.mass@9", "planet.mass@²", "sun.mass@1", "carrier.base_radius",
             "", "@", "sun..mass", "sun_mesh.stiffness@-1", "ring_mesh", "sun.bearings[].radial",
             "sun.bearings[99999999999999999999].radial", "planet_angles_deg@01"]
param_path = st.one_of(st.sampled_from(PATHS), st.sampled_from(BAD_PATHS), st.text(max_size=12))
spread = st.one_of(st.floats(0.0, 0.3), st.sampled_from([0.0, 1e-3, 5.0, 1e300]), hostile)


@st.composite
def perturbation_tables(draw) -> dict:
    """A [[montecarlo.perturbations]] table: mostly sensible, with hostile fields mixed in."""
    t = {"path": draw(st.one_of(st.sampled_from(PATHS), param_path, hostile)),
         "distribution": draw(st.one_of(st.sampled_from(["normal", "uniform", "lognormal"]),
                                        st.sampled_from(["Normal", "cauchy", ""]), hostile))}
    fields = draw(st.sets(st.sampled_from(["std", "rel_std", "half_width", "rel", "sigma", "low", "high",
                                           "per_planet", "sd", "path2"]), min_size=1, max_size=3))
    for f in fields:
        if f == "per_planet":
            t[f] = draw(st.one_of(st.booleans(), hostile))
        elif f in ("low", "high"):
            t[f] = draw(st.one_of(st.floats(-1e10, 1e11), hostile))
        else:
            t[f] = draw(spread)
    if draw(st.integers(0, 9)) == 0:
        del t["path"]
    return t


# small or clearly too large: a count in between is a valid study that only takes long
sample_counts = st.one_of(st.integers(1, 24), st.sampled_from([0, -1, 10**9 + 1, 10**30, True, 2.5, "10"]),
                          hostile.filter(lambda v: not (isinstance(v, int) and 24 < v <= 10**9)))


@st.composite
def montecarlo_tables(draw) -> dict:
    t = {"samples": draw(sample_counts),
         "perturbations": draw(st.one_of(st.lists(perturbation_tables(), max_size=3), hostile))}
    if draw(st.booleans()):
        t["seed"] = draw(st.one_of(st.integers(0, 2**32), hostile))
    if draw(st.booleans()):
        t["chunk_size"] = draw(st.one_of(st.integers(1, 40), hostile))
    if draw(st.integers(0, 2)) == 0:
        t["modes"] = draw(mode_counts)
    if draw(st.integers(0, 2)) == 0:
        t["max_frequency_hz"] = draw(max_frequencies)
    if draw(st.integers(0, 5)) == 0:
        t[draw(key_names)] = draw(hostile)
    return t


mode_counts = st.one_of(st.integers(1, 42), st.sampled_from([0, -1, 43, 10**30, True, False, 2.5, "4", None]),
                        hostile)
"""`modes` of a study: K in range, out of range, of a wrong type."""
max_frequencies = st.one_of(st.floats(1.0, 1e5), st.sampled_from([1e-300, 1e300, 1.7976931348623157e308, 0.0,
                                                                  -1.0, True, "5 kHz", None]), hostile)
"""`max_frequency_hz` of a study: sensible, tiny, huge, NaN, infinite, zero, a bool, text."""


@st.composite
def batch_values(draw, columns: int):
    """Values for solve_batch: (S, columns) of sensible and hostile numbers, or a wrong shape,
    a ragged list, text, None."""
    kind = draw(st.sampled_from(["array", "array", "array", "1d", "ragged", "empty", "3d", "junk"]))
    if kind in ("array", "1d"):
        rows = draw(st.integers(1, 6))
        cell = st.one_of(st.floats(0.01, 3e10), st.sampled_from(EDGE_FLOATS))
        vals = [[draw(cell) for _ in range(columns)] for _ in range(rows)]
        return [r[0] for r in vals] if kind == "1d" else vals
    if kind == "ragged":
        return [[1.0], [1.0, 2.0]]
    if kind == "empty":
        return draw(st.sampled_from([[], [[]], [[] for _ in range(3)]]))
    if kind == "3d":
        return [[[1.0] * columns]]
    return draw(hostile)


# ---- command lines -----------------------------------------------------------------------

NUMBER_TOKENS = ["0", "1", "2", "3", "5", "-1", "1.5", "nan", "inf", "-inf", "1e400", "10**30",
                 "1000000000000000000000000000000", "0x10", "1_000", "٣", "", " 4 ", "1e-300",
                 str(2**63), "99999"]
COMMANDS = ["example", "modes", "plot-mode", "plot-spectrum", "report", "montecarlo", "sweep",
            "plot-study"]


@st.composite
def cli_arguments(draw, files: dict) -> list:
    """An argv for `planetmodes.cli.main`: a command, a config source, options with sensible
    or hostile values, output paths that are good, missing, a directory or of an odd suffix.
    `files`: name -> path of prepared inputs and outputs (see test_fuzz.py)."""
    num = st.one_of(st.sampled_from(NUMBER_TOKENS), st.integers(-5, 40).map(str), st.text(max_size=4))
    small = st.one_of(st.integers(0, 3).map(str), st.sampled_from(NUMBER_TOKENS))
    command = draw(st.one_of(st.sampled_from(COMMANDS), st.sampled_from(["", "mode", "--help", "-x"])))
    argv = [command]
    if draw(st.integers(0, 7)) == 0:
        argv.insert(0, "--debug")
    config = draw(st.sampled_from(["example", "example", "good", "bad", "missing", "dir", "fifo",
                                   "devnull", "study", "none", "both", "mc_config"]))
    if command == "example":
        argv.append(draw(st.one_of(st.just("eritenel-parker-2009"), st.text(max_size=5))))
        if draw(st.booleans()):
            argv += ["--planets", draw(num)]
        return argv
    if command == "plot-study":
        argv.append(files[draw(st.sampled_from(["mc_study", "sweep_study", "bad", "missing", "dir",
                                                 "fifo", "devnull", "corrupt_study"]))])
    elif config in ("example", "both"):
        argv += ["--example", draw(st.sampled_from(["eritenel-parker-2009", "nope"]))]
        if draw(st.booleans()):
            argv += ["--planets", draw(st.one_of(st.sampled_from(["1", "3", "4", "7"]), num))]
        if config == "both":
            argv.append(files["good"])
    elif config != "none":
        argv.append(files[config])
    out = st.sampled_from(["png", "svg", "gif", "html", "npz", "txt", "none", "missing_dir", "dir"])

    def output(default: str) -> str:
        which = draw(st.one_of(st.just(default), out))
        return files["out_dir"] if which == "dir" else files["missing_out"] if which == "missing_dir" \
            else os.path.join(files["out"], "o" if which == "none" else f"o.{which}")

    if command == "modes":
        argv += draw(st.sampled_from([[], ["--format", "json"], ["--format", "csv"], ["--format", "xml"]]))
        if draw(st.booleans()):
            argv += ["--count", draw(num)]
        argv += draw(st.sampled_from([[], ["--method", "structured"], ["--method", "full"], ["--method", "x"]]))
    elif command in ("plot-mode", "plot-spectrum", "plot-study"):
        argv += ["-o", output("gif" if command == "plot-mode" and draw(st.booleans()) else "png")]
        if draw(st.booleans()):
            argv += ["--dpi", draw(st.one_of(st.sampled_from(["20", "40", "100000", "0"]), num))]
        if command == "plot-mode":
            argv += ["--mode", draw(st.one_of(st.sampled_from(["1", "8", "42", "43"]), num)),
                     "--frames", draw(st.sampled_from(["2", "3", "100000", "0", "x"]))]
        elif command == "plot-spectrum" and draw(st.booleans()):
            argv += ["--max-hz", draw(num)]
        elif command == "plot-study":
            argv += draw(st.sampled_from([[], ["--kind", "sweep"], ["--kind", "splitting"],
                                          ["--kind", "correlation"], ["--max-hz", "5000"]]))
    elif command == "report":
        argv += ["-o", output("html"), "--max-modes", draw(small)]
        if draw(st.booleans()):
            argv += ["--image-format", draw(st.sampled_from(["svg", "png", "jpg"]))]
    elif command == "montecarlo":
        argv += ["--out", output("npz"), "--quiet"]
        argv += ["--samples", draw(st.one_of(st.sampled_from(["1", "4", "12", "0", "-3", str(10**12),
                                                               "1000000000000000000000000000000"]),
                                             st.sampled_from(["x", "1e3", "10**30"])))]
        if draw(st.booleans()):
            argv += ["--seed", draw(num)]
        if draw(st.booleans()):
            argv += ["--threads", draw(st.sampled_from(["1", "2", "100000", str(10**30), "0", "-1", "x"]))]
        if draw(st.integers(0, 2)) == 0:
            argv += ["--modes", draw(st.one_of(st.sampled_from(["1", "9", "42", "43", "0", str(10**30)]), num))]
        if draw(st.integers(0, 2)) == 0:
            argv += ["--max-frequency-hz", draw(st.one_of(st.sampled_from(["4000", "1e-300", "1e300"]), num))]
    elif command == "sweep":
        argv += ["--out", output("npz"), "--path", draw(st.one_of(st.sampled_from(PATHS[:6]), param_path))]
        count = draw(st.one_of(st.sampled_from(["2", "3", "5", "1", "0", str(10**7), "x", "1e3"]), num)) \
            if draw(st.booleans()) else "3"
        argv += ["--values", draw(st.sampled_from(["0.1", "1e9", "nan", "-1", "x", "1e400"])),
                 draw(st.sampled_from(["0.4", "3e10", "inf", "0", "1e308"])), count]
        if count.strip().isdigit() and 3 < int(count.strip()) <= 10**6:
            argv[-1] = "3"  # a valid sweep of many points only takes long
        if draw(st.booleans()):
            argv.append("--log")
    if draw(st.integers(0, 9)) == 0:
        argv.append(draw(st.sampled_from(["--nope", "extra", "--planets", "--out"])))
    return argv
