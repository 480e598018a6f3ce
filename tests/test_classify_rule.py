"""`classify.classify` (the types, purities and best types of `Modes`) and the core's copy
of it (`_core.mode_classes`, what the single-gear path takes) against the rule written
plainly: best type = argmax of the purities (first on ties, the first NaN), purity = that
entry, "mixed" where it is below min_purity or NaN."""

import numpy as np
import pytest

import planetmodes as pm
from planetmodes import _core, classify
from planetmodes.schema import MIXED, TYPES


def _rule(pur, min_purity):
    best = [TYPES[int(np.argmax(row))] for row in pur]
    purity = np.array([row[int(np.argmax(row))] for row in pur])
    types = [b if p >= min_purity else MIXED for b, p in zip(best, purity)]
    return types, purity, best


@pytest.mark.parametrize("modes", [0, 1, 42, 1554, 2000])   # 1554: the most modes a gear has
def test_classify_follows_its_rule(modes):
    rng = np.random.default_rng(modes)
    pur = rng.random((modes, len(TYPES)))
    if modes > 3:
        pur[1] = [0.5, 0.5, 0.2]          # a tie: the first
        pur[2] = [np.nan, 0.95, 0.0]      # NaN: mixed
        if modes > 4:
            pur[4] = [0.96, np.nan, 0.97]     # a NaN after the first: numpy's argmax takes it
        pur[3, :] = 0.95                  # above min_purity
    gear = pm.examples.eritenel_parker_2009(4)
    for min_purity in (0.0, 0.5, 0.9, 1.0):
        want = _rule(pur, min_purity)
        for types, purity, best in (classify.classify(gear, None, min_purity, pur),
                                    _core.mode_classes(pur, min_purity, classify.CLASS_NAMES)):
            assert types == want[0] and best == want[2]
            np.testing.assert_array_equal(purity, want[1])
    assert modes <= 3 or types[2] == MIXED


def test_the_cores_rule_refuses_bad_arguments():
    with pytest.raises(ValueError, match=r"min_purity: must be in \[0, 1\]"):
        _core.mode_classes(np.zeros((2, 3)), -0.1, classify.CLASS_NAMES)
    with pytest.raises(ValueError, match=r"purities: expected an \(N, 3\)"):
        _core.mode_classes(np.zeros((2, 4)), 0.9, classify.CLASS_NAMES)
    with pytest.raises(ValueError, match="names: expected 4"):
        _core.mode_classes(np.zeros((2, 3)), 0.9, ("a", "b"))
