"""The virtual-bench runs the bench tests share, each made once for the session and only read
(the CAN-log tests of test_canlog.py use the runs of test_ingest.py, test_virtual.py and
test_other_benches.py)."""
import pytest

from dampfit.bench import virtual
from dampfit.bench.plan import Cycle, Plan, TestSpec

from tests.bench.plans import _plan_3cycle_slow


@pytest.fixture(scope="session")
def ingest_run():
    """Three tests of a maxwell damper at 1 kHz with noise and a load-cell offset (the
    ingestion and CAN-log round trips)."""
    tests = (TestSpec("slow", Cycle.of(amplitude=25e-3, velocity=30e-3), cycles=2),
             TestSpec("mid", Cycle.of(amplitude=5e-3, frequency=1.0), cycles=3),
             TestSpec("fast", Cycle.of(amplitude=1e-3, frequency=10.0), cycles=5))
    plan = Plan("mini", tests, pause=1.0, sample_rate=1000.0)
    return virtual.run_plan(plan, "maxwell", None, virtual.DAQ(seed=1),
                            virtual.BenchTerms(offset=80.0))


DAQ = virtual.DAQ(force_noise=0.0, displacement_noise=0.0, temperature_noise=0.0)


@pytest.fixture(scope="session")
def virtual_run():
    """An ifsd damper with a moving mass, no noise (the virtual bench's records read back with
    third-party readers)."""
    tests = (TestSpec("slow", Cycle.of(amplitude=25e-3, velocity=30e-3), cycles=1,
                      exposes=("fsd_bypass",)),
             TestSpec("fast", Cycle.of(amplitude=2.5e-3, frequency=6.37), cycles=3, mean=5e-3))
    plan = Plan("mini", tests, pause=1.0, sample_rate=1000.0)
    return virtual.run_plan(plan, "ifsd", {"t_open": 0.4}, DAQ,
                            virtual.BenchTerms(offset=150.0, moving_mass=10.0))


@pytest.fixture(scope="session")
def slow_run():
    return virtual.run_plan(_plan_3cycle_slow(), "maxwell", None, virtual.DAQ(seed=3),
                            virtual.BenchTerms(offset=40.0))
