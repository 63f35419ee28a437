"""The lot every acceptance test reads: made once for the session (the virtual bench's twelve
dampers take a few seconds), never written to by a test."""
from dataclasses import replace

import pytest

from dampfit.bench import presets, virtual

from tests.acceptance.lot import NOMINAL, SPEC, STIFF


@pytest.fixture(scope="session")
def lot(tmp_path_factory):
    root = tmp_path_factory.mktemp("lot")
    # the routine plan sampled at 500 Hz, not its 1 kHz: writing and reading the lot's CSV
    # text is most of the cost of every batch here, and the spec's points (peak velocity at
    # mid-stroke, k* at 6 Hz: 83 samples a cycle) and the Maxwell fit (c/k_s = 25 ms: 12
    # samples) read the same from half the samples
    plan = replace(presets.preset("en13802-routine"), sample_rate=500.0)
    truth = virtual.make_lot(root / "lot", 12, "maxwell", NOMINAL, scatter_pct=2.0, seed=5,
                             plan=plan, deviants={STIFF: {"c1_rebound": 1.3, "c2_rebound": 1.3}})
    (root / "lot" / "D0099").mkdir()
    (root / "lot" / "D0099" / "run.csv").write_text("time;force\nnot;numbers\n")
    spec = root / "spec.toml"
    spec.write_text(SPEC)
    return root, truth, spec
