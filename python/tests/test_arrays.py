"""Arrays in and out: what is refused, with which message, and what is not copied."""

import tracemalloc

import numpy as np
import pytest

import ugv
from conftest import TANKS

N = 1_000_000


def test_nan_is_refused_naming_the_sample():
    u = np.zeros((100, 1))
    y = np.ones((100, 1))
    y[42, 0] = np.nan
    with pytest.raises(ugv.InputError, match=r"estimation: y: a non-finite value \(nan\) at "
                                             r"sample 42, channel 0"):
        ugv.data_from_arrays(u, y, 1.0)


def test_a_wrong_shape_is_refused():
    with pytest.raises(ugv.InputError, match="3 dimensions"):
        ugv.data_from_arrays(np.zeros((10, 1, 1)), np.zeros((10, 1)), 1.0)
    with pytest.raises(ugv.InputError, match="10 input samples but 9 output samples"):
        ugv.data_from_arrays(np.zeros((10, 1)), np.zeros((9, 1)), 1.0)
    with pytest.raises(ugv.InputError, match="an empty array"):
        ugv.data_from_arrays(np.zeros((0, 1)), np.zeros((0, 1)), 1.0)
    model = ugv.identify(ugv.load_data(str(TANKS), ["uEst"], ["yEst"], 4.0), "arx").model
    with pytest.raises(ugv.InputError, match=r"u: 2 columns where 1 are needed"):
        model.simulate(np.zeros((10, 2)))


def test_a_wrong_dtype_is_a_type_error_not_a_silent_conversion():
    with pytest.raises(TypeError, match=r"u: dtype int64 where float64 is needed"):
        ugv.data_from_arrays(np.zeros((10, 1), dtype=np.int64), np.zeros((10, 1)), 1.0)
    model = ugv.identify(ugv.load_data(str(TANKS), ["uEst"], ["yEst"], 4.0), "arx").model
    with pytest.raises(TypeError, match=r"u: expected a numpy array of float64, got list"):
        model.simulate([[0.0]] * 10)
    with pytest.raises(TypeError, match=r"y: dtype float32 where float64 is needed"):
        model.predict(np.zeros((10, 1)), np.zeros((10, 1), dtype=np.float32))


def test_a_bad_sample_time_and_preprocessing_are_input_errors():
    u, y = np.zeros((10, 1)), np.zeros((10, 1))
    with pytest.raises(ugv.InputError, match="sample_time_s"):
        ugv.data_from_arrays(u, y, 0.0)
    with pytest.raises(ugv.InputError, match="lowpass_hz"):
        ugv.data_from_arrays(u, y, 1.0, lowpass_hz=0.7)
    with pytest.raises(ugv.InputError, match="detrend: 'cubic' is not one of"):
        ugv.data_from_arrays(u, y, 1.0, detrend="cubic")


def test_a_million_sample_experiment_is_viewed_not_copied():
    rng = np.random.default_rng(1)
    u = np.asfortranarray(rng.standard_normal((N, 2)))
    y = np.asfortranarray(rng.standard_normal((N, 2)))
    data = ugv.data_from_arrays(u, y, 0.01)
    experiment = data.estimation.experiments[0]
    tracemalloc.start()
    views = [experiment.u for _ in range(10)]
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    # Ten views of a 16 MB channel block allocate no element storage (bound: 1 MB in all).
    assert peak < 1 << 20
    assert all(np.shares_memory(v, views[0]) for v in views)
    assert not views[0].flags.owndata and views[0].shape == (N, 2)
    views[0][5, 1] = 123.0  # a view of the library's storage: the write is seen by the next one
    assert experiment.u[5, 1] == 123.0
    np.testing.assert_array_equal(experiment.y, y)


def test_a_million_sample_free_run_comes_back_without_a_copy():
    model = ugv.identify(ugv.load_data(str(TANKS), ["uEst"], ["yEst"], 4.0), "arx").model
    u = np.asfortranarray(np.sin(np.arange(N, dtype=np.float64) / 1000.0).reshape(N, 1) + 5.0)
    tracemalloc.start()
    free = model.simulate(u)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    # The 8 MB result is the library's own matrix handed over: numpy allocated no copy of it.
    assert free.shape == (N, 1) and not free.flags.owndata
    assert peak < 1 << 20
    assert np.isfinite(free).all()
