"""BLAS on one thread while a fit runs (dampfit.fitting.blas), and given back afterwards."""
import threading

import numpy as np
import pytest
from threadpoolctl import threadpool_info, threadpool_limits

from dampfit.fitting import blas
from dampfit.fitting.identify import Fitter


def blas_threads() -> list[int]:
    return [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]


@pytest.fixture
def two_blas_threads():
    """BLAS set to two threads around the test (whatever the machine or the run set)."""
    if not blas_threads():
        pytest.skip("no BLAS library that threadpoolctl sees")
    with threadpool_limits(2, user_api="blas"):
        yield


def test_the_limit_holds_inside_and_is_given_back(two_blas_threads):
    assert set(blas_threads()) == {2}
    with blas.one_blas_thread():
        assert set(blas_threads()) == {1}
        with blas.one_blas_thread():  # nested: still one, and the outer block's limit stays
            assert set(blas_threads()) == {1}
        assert set(blas_threads()) == {1}
    assert set(blas_threads()) == {2}


def test_a_fit_in_another_thread_leaves_blas_as_it_is(two_blas_threads):
    """Outside the main thread nothing is changed (whether a library's thread count is the
    thread's or the process's depends on its build), and a main-thread block holds while
    another thread's block opens and closes."""
    seen = {}

    def other(key, block):
        if block:
            with blas.one_blas_thread():
                seen[key] = blas_threads()
        else:
            seen[key] = blas_threads()

    for key, block in (("without", False), ("with", True)):
        t = threading.Thread(target=other, args=(key, block))
        t.start()
        t.join(10)
    assert seen["with"] == seen["without"]
    with blas.one_blas_thread():
        t = threading.Thread(target=other, args=("inner", True))
        t.start()
        t.join(10)
        assert set(blas_threads()) == {1}
    assert set(blas_threads()) == {2}


def test_a_fit_runs_its_linear_algebra_on_one_thread(two_blas_threads, monkeypatch):
    """The residual (and with it the solver's SVD, in the same call of Fitter._minimize) sees
    BLAS on one thread; afterwards the caller's setting is back."""
    from dampfit.fitting.identify import identify
    from tests.fitting.test_identify import TRUTH, campaign, subset

    seen = []
    real = Fitter.simulate_all

    def spy(self, values, serial=False):
        seen.append(set(blas_threads()))
        return real(self, values, serial)

    monkeypatch.setattr(Fitter, "simulate_all", spy)
    camp, _ = campaign("maxwell", TRUTH, plan=subset({"speed30-1hz", "speed30-3hz"}))
    fit = identify(camp, "maxwell", progress=False)
    assert np.isfinite(fit.metrics["nrmse"])
    assert seen and all(s == {1} for s in seen)
    assert set(blas_threads()) == {2}


def test_a_process_threadpoolctl_cannot_inspect_still_fits(monkeypatch):
    """threadpoolctl failing on an odd BLAS build leaves BLAS alone: the block runs."""
    import threadpoolctl

    def broken(*a, **k):
        raise RuntimeError("cannot inspect")

    monkeypatch.setattr(blas, "_controller", None)
    monkeypatch.setattr(threadpoolctl, "ThreadpoolController", broken)
    ran = []
    with blas.one_blas_thread():
        ran.append(True)
    assert ran == [True] and blas._controller is False
