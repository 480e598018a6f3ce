"""The published numbers: Table 2 and the figure captions of Eritenel & Parker (2009)."""

import numpy as np
import pytest

import planetmodes as pm

TABLE2 = {
    4: [953, 3120, 3120, 3251, 3743, 5426, 5426, 8177, 8537, 8537],
    5: [1011, 3068, 3068, 3114, 3670, 5184, 5184, 8177, 8177, 8506],
}


@pytest.mark.parametrize("planets", [4, 5])
@pytest.mark.parametrize("method", ["full", "auto"])
def test_table2(planets, method):
    f = pm.examples.eritenel_parker_2009(planets=planets).modes(method=method).frequencies_hz
    np.testing.assert_allclose(f[:10], TABLE2[planets], rtol=1e-3)


@pytest.mark.parametrize("caption_hz", [10591, 25696, 80538])
def test_figure_captions(caption_hz):
    f = pm.examples.eritenel_parker_2009(planets=4).modes().frequencies_hz
    assert np.min(np.abs(f - caption_hz)) / caption_hz < 3e-3


def test_eigenvalues_only_path_agrees():
    # eigenvalues only use the root-free QL (dsterf), the vectors path Givens QL
    # (dsteqr): both backward stable, so they agree to a few eps * max|lambda|
    # (the repeated pairs of the tuned gear split differently within that)
    gear = pm.examples.eritenel_parker_2009(planets=4)
    f_values, f_full = gear.natural_frequencies_hz(), gear.modes("full").frequencies_hz
    lam_values, lam_full = (2 * np.pi * f_values) ** 2, (2 * np.pi * f_full) ** 2
    n = len(lam_full)
    assert np.abs(lam_values - lam_full).max() <= 4 * n * np.finfo(float).eps * lam_full.max()
    np.testing.assert_allclose(f_values, f_full, rtol=1e-8)
