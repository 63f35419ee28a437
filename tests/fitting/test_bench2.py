"""The second independent bench (``tests/fitting/independent2.py``, written from the physics
alone: BDF2, an arctan friction, a valve clock from the speed's change of sign, a lab's
programme in German-locale files, the base damper drawn at random) checked against a closed
form and on halving its step, and the FSD by-pass found beside a thermal fade and beside a
free play on it: the pairs that showed the kernel's reservoir refilling late (it waited for
1 mm/s in the new direction; with a free play the piston's +-0 speed restarted its clock).
The draws are those of seed 7 that found it.
"""
from __future__ import annotations

import numpy as np
import pytest

from dampfit.bench.ingest import ingest
from dampfit.fitting.diagnosis import diagnose, diagnosis_document

from tests.fitting import independent2 as ib
from tests.fitting.test_diagnose_triples import PARAMS, TOL


def test_the_second_bench_meets_the_linear_maxwell_closed_form():
    assert ib.maxwell_check() < 1e-3


@pytest.mark.slow
def test_the_second_bench_converges_as_its_step_halves():
    assert ib.convergence_check() < 1e-3


@pytest.mark.slow
@pytest.mark.parametrize("i,effects", [(3, ("fsd_bypass", "thermal_fade")),
                                       (4, ("fsd_bypass", "backlash"))],
                         ids=["fsd+thermal", "fsd+backlash"])
def test_an_fsd_bypass_beside_another_effect_on_the_second_bench(tmp_path, i, effects):
    rng = np.random.default_rng([7, i])
    truth = ib.draw_truth(rng, effects)
    folder = ib.write_campaign(tmp_path / "c", truth, seed=7 * 1000 + i)
    d = diagnosis_document(diagnose(ingest([folder]), progress=False))
    found = {f["effect"]: f for f in d["findings"]}
    assert set(found) == set(effects), sorted(found)
    for e in effects:
        for p in PARAMS[e]:
            got = found[e]["params"][p]["value"]
            assert got == pytest.approx(truth[p], rel=TOL.get(p, 0.10)), (p, got, truth[p])
    # what is left is the valve's opening and closing lag (the kernel's one tau_valve of
    # 30 ms against the bench's 15 ms opening, 5 ms closing): under 3 %
    assert d["final_metrics"]["holdout_nrmse"] < 0.03
