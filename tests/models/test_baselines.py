"""The fast scikit-learn prediction path gives the same numbers as ``predict``."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.ensemble import RandomForestRegressor
from sklearn.linear_model import Ridge
from sklearn.svm import SVR

from auvid.models.baselines import regressor_predict


@pytest.mark.parametrize("reg", [RandomForestRegressor(n_estimators=5, max_depth=4, random_state=0),
                                 RandomForestRegressor(n_estimators=4, max_samples=0.5,
                                                       random_state=1),
                                 Ridge(alpha=1e-3), SVR(C=1.0)])
@pytest.mark.parametrize("rows", [1, 3, 50])
def test_regressor_predict_equals_predict(reg, rows):
    rng = np.random.default_rng(0)
    X = rng.normal(size=(200, 6)).astype(np.float32)
    reg.fit(X, X[:, 0] - 2 * X[:, 1] ** 2 + 0.1 * rng.normal(size=200))
    Xq = rng.normal(size=(rows, 6)).astype(np.float32)
    np.testing.assert_allclose(regressor_predict(reg, Xq), reg.predict(Xq), rtol=1e-12,
                               atol=1e-12)
