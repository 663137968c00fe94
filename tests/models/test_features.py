"""Windows are aligned with their targets, scaling uses fit samples only, splits do not overlap."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from auvid.data.schema import COLUMNS
from auvid.models.features import (
    Envelope,
    SampleError,
    Scaler,
    check_inputs,
    split_training_tests,
    target_of,
    windows_of_test,
)


def frame(n=50, offset=0.0):
    t = np.arange(n) * 0.04
    cols = {c: np.sin(t * (i + 1)) + offset for i, c in enumerate(COLUMNS[1:])}
    return pd.DataFrame({"t": t, **cols})


def test_window_alignment():
    f = frame()
    w = windows_of_test(f, ["u", "phi", "delta1"], ["u", "v"], window=5)
    assert w.x.shape == (50 - 5, 5, 3)
    k = w.k[7]
    np.testing.assert_array_equal(w.x[7, -1], f.loc[k, ["u", "phi", "delta1"]].to_numpy(float))
    np.testing.assert_array_equal(w.x[7, 0], f.loc[k - 4, ["u", "phi", "delta1"]].to_numpy(float))
    assert w.nu_next[7, 1] == f.loc[k + 1, "v"]
    np.testing.assert_allclose(target_of(w, "increment")[7], f.loc[k + 1, ["u", "v"]].to_numpy(float)
                               - f.loc[k, ["u", "v"]].to_numpy(float))
    assert w.state.shape == (45, 12) and w.rudders.shape == (45, 2)


def test_too_short_test_is_a_clear_error():
    with pytest.raises(SampleError, match="too few for window 10"):
        windows_of_test(frame(8), ["u"], ["u"], window=10, name="short")


def test_split_holds_out_the_end_of_every_test_and_scaling_ignores_it():
    tables = {"a": frame(100), "b": frame(100, offset=5.0)}
    fit, es = split_training_tests(tables, ["u", "v"], ["u"], 4, 0.2)
    for i in range(2):
        assert fit.k[fit.test == i].max() + 1 < es.k[es.test == i].min()  # target rows disjoint
    scaler = Scaler.fit(fit.x, target_of(fit, "increment"))
    tables_changed = {"a": frame(100), "b": frame(100, offset=5.0)}
    tables_changed["a"].loc[85:, "u"] += 100.0  # only the early-stopping part changes
    fit2, _ = split_training_tests(tables_changed, ["u", "v"], ["u"], 4, 0.2)
    np.testing.assert_allclose(Scaler.fit(fit2.x, target_of(fit2, "increment")).x_mean,
                               scaler.x_mean)


def test_input_checks_and_envelope():
    with pytest.raises(SampleError, match="not state/actuator columns"):
        check_inputs(["u", "speed"], ["u"])
    with pytest.raises(SampleError, match="missing"):
        check_inputs(["u", "delta1"], ["u", "v"])
    env = Envelope.fit(np.array([[[0.0, 1.0]], [[1.0, 3.0]]]), ["a", "b"], margin=0.5)
    np.testing.assert_allclose(env.low, [-0.5, 0.0])
    np.testing.assert_allclose(env.high, [1.5, 4.0])
    assert env.violation(np.array([[0.0, 2.0]])) is None
    assert env.violation(np.array([[0.0, 2.0], [2.0, 2.0]])) == (1, 0)


def test_rollout_segments_stay_inside_their_side_of_the_cut():
    from auvid.models.features import segments_of_test, split_training_segments

    f = frame(n=60)
    seg = segments_of_test(f, ["u", "v"], window=5, horizon=3, stride=2)
    assert seg.shape == (len(range(0, 60 - 8 + 1, 2)), 8, 2)
    np.testing.assert_array_equal(seg[1, :, 0], f["u"].to_numpy()[2:10])
    fit, es = split_training_segments({"a": f}, ["u"], window=5, horizon=3, es_fraction=0.25,
                                      stride=1)
    cut = 45
    u = f["u"].to_numpy()
    # a fit segment's last row is before the cut; an early-stopping one predicts rows >= cut only
    last_rows = [int(np.flatnonzero(np.isclose(u, s[-1, 0]))[0]) for s in fit]
    assert max(last_rows) == cut - 1
    first_targets = [int(np.flatnonzero(np.isclose(u, s[5, 0]))[0]) for s in es]
    assert min(first_targets) == cut


def test_smoothed_increment_is_the_central_difference_and_never_leaves_its_rows():
    n = 40
    t = np.arange(n) * 0.04
    f = pd.DataFrame({"t": t, **{c: 0.0 * t for c in COLUMNS[1:]}})
    f["u"] = 1.0 + 0.5 * t**2  # quadratic: the central difference is exact at k + 1/2
    w = windows_of_test(f, ["u"], ["u"], window=4, stop=30, smoothing=3)
    exact = 0.5 * (t[w.k + 1] ** 2 - t[w.k] ** 2)
    inner = w.k + 3 <= 29
    np.testing.assert_allclose(w.increment[inner, 0], exact[inner], rtol=1e-9)
    # near the stop row the half-width shrinks to 1: the plain difference of rows < stop
    np.testing.assert_allclose(w.increment[-1, 0], f["u"][29] - f["u"][28])
    plain = windows_of_test(f, ["u"], ["u"], window=4, stop=30)
    np.testing.assert_allclose(target_of(plain, "increment"), plain.nu_next - plain.nu_now)
    # on noise, smoothing shrinks the target's spread by about 2h - 1
    rng = np.random.default_rng(0)
    f["u"] = rng.normal(size=n)
    s1 = np.std(windows_of_test(f, ["u"], ["u"], window=4).increment)
    s3 = np.std(windows_of_test(f, ["u"], ["u"], window=4, smoothing=3).increment)
    assert s3 < 0.5 * s1
    with pytest.raises(SampleError, match="target_smoothing"):
        windows_of_test(f, ["u"], ["u"], window=4, smoothing=0)
