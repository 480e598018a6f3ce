"""The package layout: what `import planetmodes` loads, the lazy public names, the re-exports,
and the shared names of `planetmodes.schema`."""

import importlib
import subprocess
import sys

import pytest

import planetmodes as pm
from planetmodes import _core, classify, config, schema, toml

HEAVY = ("matplotlib", "dask", "scipy")


def _heavy_modules_after(statement: str) -> str:
    code = f"{statement}; import sys; print(sorted(m for m in {HEAVY!r} if m in sys.modules))"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.strip()


def test_import_planetmodes_loads_no_heavy_dependency():
    assert _heavy_modules_after("import planetmodes") == "[]"


def test_plotting_package_imports_matplotlib_only_when_drawing():
    assert _heavy_modules_after("import planetmodes.plotting, planetmodes.report") == "[]"


@pytest.mark.parametrize("name, module", [
    ("MonteCarlo", "planetmodes.studies.montecarlo"), ("MonteCarloResult", "planetmodes.studies.montecarlo"),
    ("sweep", "planetmodes.studies.sweep"), ("SweepResult", "planetmodes.studies.sweep"),
    ("solve_batch", "planetmodes.studies.batch"), ("BatchResult", "planetmodes.studies.batch"),
    ("Normal", "planetmodes.studies.distributions"), ("Uniform", "planetmodes.studies.distributions"),
    ("Lognormal", "planetmodes.studies.distributions"),
    ("track_modes", "planetmodes.tracking"), ("TrackResult", "planetmodes.tracking"),
])
def test_lazy_public_names_are_the_module_objects(name, module):
    assert getattr(pm, name) is getattr(importlib.import_module(module), name)
    assert name in dir(pm) and name in pm.__all__


def test_every_public_name_resolves_and_unknown_names_raise():
    namespace = {}
    exec("from planetmodes import *", namespace)
    assert set(pm.__all__) <= set(namespace)
    with pytest.raises(AttributeError, match="no_such_name"):
        pm.no_such_name  # noqa: B018


def test_config_re_exports_the_toml_functions():
    for name in ("load_toml", "loads_toml", "dumps_toml"):
        assert getattr(config, name) is getattr(toml, name)
    with pytest.raises(AttributeError):
        config.no_such_name  # noqa: B018


def test_schema_tolerances_are_the_cores():
    assert schema.GROUP_RTOL == _core.GROUP_RTOL == classify.DEFAULT_RTOL == 1e-8
    assert schema.GROUP_ATOL == _core.GROUP_ATOL == 1e-12
    assert schema.SPLIT_TOL == _core.SPLIT_TOL == 1e-6


def test_schema_names_match_the_gear():
    gear = pm.examples.eritenel_parker_2009(planets=3)
    assert gear.body_names() == schema.body_names(3) == ["sun", "ring", "carrier", "planet1", "planet2", "planet3"]
    labels = gear.dof_labels()
    assert labels[:6] == [f"sun.{d}" for d in schema.DOF_NAMES]
    assert labels[schema.DOFS_PER_BODY * schema.body_index("planet", 2) + schema.Z] == "planet2.z"
    assert [schema.body_index(b) for b in schema.CENTRAL_MEMBERS] == [0, 1, 2]
    with pytest.raises(ValueError, match="body"):
        schema.body_index("planet")


def test_type_codes_and_labels():
    # codes are indices into TYPES (as in the core's `types` arrays); every type and "mixed"
    # has one short label, the one the mode table prints
    assert schema.TYPES == ("rotational-axial", "translational-tilting", "planet")
    assert [schema.short_label(t) for t in (*schema.TYPES, schema.MIXED)] == ["R-A", "T-T", "P", "mixed"]
    assert all(schema.SHORT_CODES[c] == t for c, t in zip(("RA", "TT", "P"), schema.TYPES))
    modes = pm.examples.eritenel_parker_2009(planets=4).modes()
    first = modes.table(count=1).splitlines()[1].split()
    assert first[2] == schema.short_label(modes.types[0]) == "R-A"
