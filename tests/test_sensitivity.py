"""Sensitivities: analytic eigenvalue derivatives against central differences of the
exact solve, splitting rates of degenerate groups, the structural zeros of tuned gears
and Euler's sum rules."""

import math

import numpy as np
import pytest

import planetmodes as pm
from planetmodes import _core, examples
from planetmodes.config import ConfigError
from planetmodes.studies.paths import nominal_value, resolve_path

# one path of every kind: angles, base radii, masses and inertias, mass centres,
# axial positions, stiffness centres, stiffnesses, one planet's and tied ones
PATHS = ["helix_angle_deg", "sun_pressure_angle_deg", "ring_pressure_angle_deg", "planet_angles_deg@2",
         "sun.base_radius", "ring.base_radius", "planet.base_radius@1", "planet.mass@3", "sun.polar_inertia",
         "carrier.tilt_inertia", "planet.mass_center@2", "sun.mass_center", "sun.bearings[0].axial_position",
         "planet.bearings[1].axial_position@1", "sun_mesh.stiffness_center@2", "ring_mesh.stiffness_center@3",
         "ring_mesh.tilt_stiffness@1", "sun_mesh.stiffness@3", "carrier.bearings[0].radial",
         "planet.bearings[*].tilt", "ring_mesh.stiffness", "ring.bearings[*].torsional + carrier.bearings[*].torsional"]


def mistuned(seed: int):
    """A random mistuned, unequally spaced 3-planet gear with off-datum mass and stiffness
    centres: every eigenvalue simple, every parameter kind in play."""
    rng = np.random.default_rng(seed)
    g = examples.eritenel_parker_2009(3)
    changes = {}
    for path in ["sun_mesh.stiffness", "ring_mesh.stiffness", "planet.mass", "planet.polar_inertia",
                 "planet.bearings[*].radial", "ring_mesh.tilt_stiffness", "sun_mesh.tilt_stiffness"]:
        targets = resolve_path(g, path)
        base = [nominal_value(g, t) for t in targets]
        changes[path] = [b * rng.uniform(0.85, 1.15) if b else rng.uniform(1e6, 1e7) for b in base]
    changes["planet_angles_deg"] = [0.0, 120.0 + rng.uniform(-8, 8), 240.0 + rng.uniform(-8, 8)]
    changes["helix_angle_deg"] = rng.uniform(10, 30)
    changes["planet.mass_center"] = list(rng.uniform(-2e-3, 2e-3, 3))
    changes["sun.mass_center"] = rng.uniform(-2e-3, 2e-3)
    changes["sun_mesh.stiffness_center"] = list(rng.uniform(-3e-3, 3e-3, 3))
    changes["ring_mesh.stiffness_center"] = list(rng.uniform(-3e-3, 3e-3, 3))
    return g.replace(changes)


def shifted(gear, path, h):
    """`gear` with every value `path` addresses moved by h (config units)."""
    return gear.replace({path: [nominal_value(gear, t) + h for t in resolve_path(gear, path)]})


def step(gear, path):
    v = max(abs(nominal_value(gear, t)) for t in resolve_path(gear, path))
    return 1e-5 * (v if v else 1e-2), (v if v else 1e-2)


def separated(lam, rel=1e-3):
    """Modes whose eigenvalue is positive and apart from its neighbours by `rel`."""
    gaps = np.diff(lam)
    ok = lam > 0
    ok[1:] &= gaps > rel * lam[1:]
    ok[:-1] &= gaps > rel * lam[1:]
    return ok


@pytest.mark.parametrize("seed", [1, 2])
def test_every_derivative_matches_a_central_difference(seed):
    g = mistuned(seed)
    m = g.modes("full")
    s = m.sensitivity(PATHS)
    lam = m.eigenvalues
    ok = separated(lam)
    assert ok.sum() > 20
    for j, path in enumerate(PATHS):
        h, unit = step(g, path)
        lp = shifted(g, path, h).modes("full").eigenvalues
        lm = shifted(g, path, -h).modes("full").eigenvalues
        fd = (lp - lm) / (2 * h)
        an = s.eigenvalue[:, j]
        # relative 1e-6, plus the difference's noise (eigenvalues to ~1e-14 relative over 2h)
        # and the analytic sums' round-off (1e-10 lambda per unit)
        tol = 1e-6 * np.abs(fd) + 1e-14 * lam / h + 1e-10 * lam / unit
        bad = ok & (np.abs(an - fd) > tol)
        assert not bad.any(), (path, np.flatnonzero(bad) + 1, an[bad], fd[bad])
        # the normalized frequency sensitivity from the same numbers
        theta = np.mean([nominal_value(g, t) for t in resolve_path(g, path)])
        assert np.allclose(s.frequency[ok, j], theta * an[ok] / (2 * lam[ok]), rtol=1e-12, atol=0)


def test_dk_of_the_core_matches_a_difference_of_k():
    g = mistuned(3)
    names = _core.param_names(g.planets, g._counts)
    for name in ["helix_angle_deg", "planet_angles_deg@3", "planet.base_radius@2", "sun_mesh.stiffness_center@1"]:
        s = names.index(name)
        dk = _core.stiffness_derivative(g.planets, g._counts, g._params, s)
        h = 1e-6 * max(abs(g._params[s]), 1e-2)
        xp, xm = g._params.copy(), g._params.copy()
        xp[s] += h
        xm[s] -= h
        fd = (_core.stiffness_matrix(g.planets, g._counts, xp) - _core.stiffness_matrix(g.planets, g._counts, xm)) / (2 * h)
        assert np.array_equal(dk, dk.T)
        assert np.abs(dk - fd).max() <= 1e-6 * np.abs(fd).max(), name
    dm = _core.mass_derivative(g.planets, g._counts, g._params, names.index("planet.mass@2"))
    assert dm.sum() == 3.0 and np.array_equal(np.flatnonzero(dm), 6 * 4 + np.array([3, 4, 5]))


def test_sum_rules():
    """Euler: lambda is homogeneous of degree 1 in the stiffnesses and -1 in the masses."""
    g = mistuned(4)
    m = g.modes("full")
    names = [n for n in _core.param_names(g.planets, g._counts) if n != "carrier.base_radius"]
    units = {p.name: p.unit for p in pm.parameters.TABLE}
    kind = [units[n.partition("@")[0].rsplit(".", 1)[-1]] for n in names]
    stiff = [n for n, u in zip(names, kind) if u in ("N/m", "N m/rad")]
    mass = [n for n, u in zip(names, kind) if u in ("kg", "kg m^2")]
    s = m.sensitivity(stiff + mass)
    moving = m.eigenvalues > 0
    k_sum = s.frequency[:, :len(stiff)].sum(axis=1)
    m_sum = s.frequency[:, len(stiff):].sum(axis=1)
    assert np.allclose(k_sum[moving], 0.5, atol=1e-9)
    assert np.allclose(m_sum[moving], -0.5, atol=1e-9)


def test_degenerate_pairs_split_at_the_rates():
    g = examples.eritenel_parker_2009(4)
    m = g.modes()
    path = "sun_mesh.stiffness@1"
    s = m.sensitivity([path, "sun_mesh.stiffness"])
    pairs = [grp for grp in s.groups if len(grp) == 2]
    assert len(pairs) >= 6
    h = 1e-4 * nominal_value(g, resolve_path(g, path)[0])
    mp, mm = shifted(g, path, h).modes("full"), shifted(g, path, -h).modes("full")
    lp, lm = mp.eigenvalues, mm.eigenvalues
    # what the solves' own errors (their relative bounds times lambda) can move a central
    # difference by: a finite difference of computed eigenvalues is held to that, no closer
    noise = (mp.error_bounds * lp + mm.error_bounds * lm) / (2 * h)
    split = 0
    for grp in pairs:
        rates, basis = s.splitting(grp[0] + 1, path)
        assert np.allclose(basis.T @ g.mass_matrix() @ basis, np.eye(2), atol=1e-12)
        assert np.array_equal(s.eigenvalue[grp, 0], rates)
        # the branches cross: the lower at +h continues the upper at -h
        lo, hi = grp
        fd_lo = (lp[lo] - lm[hi]) / (2 * h)
        fd_hi = (lp[hi] - lm[lo]) / (2 * h)
        tol = 1e-4 * np.abs(rates).max() + noise[lo] + noise[hi]
        assert abs(fd_lo - rates[0]) <= tol and abs(fd_hi - rates[1]) <= tol, (grp, rates, fd_lo, fd_hi, tol)
        split += rates[1] - rates[0] > 1e-3 * np.abs(rates).max()
        # a tuned change moves the pair as a pair
        tuned_rates, _ = s.splitting(grp[0] + 1, "sun_mesh.stiffness")
        assert abs(tuned_rates[1] - tuned_rates[0]) <= 1e-9 * np.abs(tuned_rates).max()
    assert split >= 3   # one planet's mesh splits the translational-tilting pairs


CENTRAL_RADIAL_TILT = ["sun.bearings[*].radial", "ring.bearings[*].radial", "carrier.bearings[*].radial",
                       "sun.bearings[*].tilt", "ring.bearings[*].tilt", "carrier.bearings[*].tilt"]
CENTRAL_TORSION_AXIAL = ["sun.bearings[*].axial", "ring.bearings[*].axial", "carrier.bearings[*].axial",
                         "ring.bearings[*].torsional", "carrier.bearings[*].torsional"]
CENTRAL_INERTIA = [f"{b}.{f}" for b in ("sun", "ring", "carrier") for f in ("mass", "tilt_inertia", "polar_inertia")]


@pytest.mark.parametrize("planets", [3, 4, 5])
def test_structural_zeros_of_tuned_gears(planets):
    g = examples.eritenel_parker_2009(planets)
    m = g.modes()
    paths = CENTRAL_RADIAL_TILT + CENTRAL_TORSION_AXIAL + CENTRAL_INERTIA
    s = m.sensitivity(paths)
    types = np.array(m.types)
    cols = {p: j for j, p in enumerate(paths)}
    ra, tt, pl = (types == t for t in ("rotational-axial", "translational-tilting", "planet"))
    assert ra.any() and tt.any()
    zero = 1e-11   # normalized: round-off of the projections, against O(0.01..1) elsewhere

    def check(rows, which):
        f = s.frequency[np.ix_(rows, [cols[p] for p in which])]
        assert np.abs(f).max() <= zero, (which, np.abs(f).max())

    check(ra, CENTRAL_RADIAL_TILT)
    check(tt, CENTRAL_TORSION_AXIAL)
    if pl.any():
        check(pl, paths)
    # and they are not all zero elsewhere
    assert np.abs(s.frequency[np.ix_(tt, [cols[p] for p in CENTRAL_RADIAL_TILT])]).max() > 1e-4


def test_tables_and_errors():
    m = examples.eritenel_parker_2009(4).modes()
    s = m.sensitivity(["ring_mesh.stiffness", "planet.mass", "helix_angle_deg"])
    assert s.eigenvalue.shape == s.frequency.shape == (len(m), 3)
    assert s.units == ["N/m", "kg", "deg"]
    rows = s.rows(8, top=2)
    assert [r["mode"] for r in rows] == [8, 8] and abs(rows[0]["normalized"]) >= abs(rows[1]["normalized"])
    text = m.sensitivity_table(8, top=3)
    assert text.splitlines()[0].startswith("mode 8:") and len(text.splitlines()) == 5
    assert len(s.records()) == 3 * len(m)
    # per degree: pi/180 of the per-rad derivative, so theta df/dtheta is unit-free
    with pytest.raises(ConfigError, match="sun.nonsense"):
        m.sensitivity(["sun.nonsense"])
    with pytest.raises(ValueError, match="mode: must be 1"):
        s.table(0)
    with pytest.raises(ValueError, match="path: not one"):
        s.splitting(2, "sun.mass")
    # every planet angle at once: a rotation of the planet set, a symmetry of this gear
    rot = m.sensitivity(["planet_angles_deg"]).eigenvalue[:, 0]
    assert np.abs(rot).max() <= 1e-9 * m.eigenvalues.max()
    full = m.sensitivity()
    assert "planet_angles_deg" in full.paths and "carrier.base_radius" not in full.paths
    assert np.isfinite(full.eigenvalue).all() and np.isfinite(full.frequency).all()


def test_degrees_follow_the_chain_rule():
    g = mistuned(5)
    m = g.modes("full")
    s = m.sensitivity(["helix_angle_deg"])
    names = _core.param_names(g.planets, g._counts)
    raw = _core.eigenvalue_derivatives(g.planets, g._counts, g._params, m.shapes, m.eigenvalues,
                                       [1] * len(m), [names.index("helix_angle_deg")])
    assert np.allclose(s.eigenvalue[:, 0], raw[0] * math.pi / 180, rtol=1e-14, atol=0)


def test_held_dofs():
    """A gear with its ring held: the modes live on the free DOFs, the formula holds."""
    g = pm.PlanetaryGear.from_dict(examples.held_ring_config())
    m = g.modes()
    paths = ["sun_mesh.stiffness@1", "planet.mass@2", "helix_angle_deg"]
    s = m.sensitivity(paths)
    lam = m.eigenvalues
    ok = separated(lam)
    for j, path in enumerate(paths):
        h, unit = step(g, path)
        fd = (shifted(g, path, h).modes().eigenvalues - shifted(g, path, -h).modes().eigenvalues) / (2 * h)
        tol = 1e-6 * np.abs(fd) + 1e-14 * lam / h + 1e-10 * lam / unit
        assert np.all(np.abs(s.eigenvalue[ok, j] - fd[ok]) <= tol[ok]), path
