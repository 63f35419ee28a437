"""Plans the bench tests share."""
from dampfit.bench.plan import Cycle, Plan, TestSpec


def _plan_3cycle_slow():
    """Slow tests recorded for 3 cycles in all, the first a cosine ramp (what a lab does when
    a cycle takes 16 s), beside ordinary faster tests."""
    slow = dict(cycles=2, ramp_cycles=1, settle_cycles=0)
    tests = (TestSpec("A25-v10", Cycle.of(amplitude=25e-3, velocity=10e-3), **slow),
             TestSpec("A50-v30", Cycle.of(amplitude=50e-3, velocity=30e-3), **slow),
             TestSpec("A25-v100", Cycle.of(amplitude=25e-3, velocity=100e-3)),
             TestSpec("v30-f2", Cycle.of(frequency=2.0, velocity=30e-3)),
             TestSpec("fast", Cycle.of(amplitude=0.5e-3, frequency=10.0)))
    return Plan("slow3", tests, pause=2.0, sample_rate=500.0)
