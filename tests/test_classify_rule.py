"""`classify.classify` (the types, purities and best types of `Modes`) against its rule
written plainly: best type = argmax of the purities (first on ties), purity = that entry,
"mixed" where it is below min_purity or NaN."""

import numpy as np
import pytest

import planetmodes as pm
from planetmodes import classify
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
        pur[3, :] = 0.95                  # above min_purity
    gear = pm.examples.eritenel_parker_2009(4)
    for min_purity in (0.0, 0.5, 0.9, 1.0):
        types, purity, best = classify.classify(gear, None, min_purity, pur)
        want = _rule(pur, min_purity)
        assert types == want[0] and best == want[2]
        np.testing.assert_array_equal(purity, want[1])
    assert modes <= 3 or types[2] == MIXED
