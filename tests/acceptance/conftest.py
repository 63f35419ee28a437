"""The lot every acceptance test reads: made once for the session (the virtual bench's twelve
dampers take a few seconds), never written to by a test."""
import pytest

from dampfit.bench import virtual

from tests.acceptance.lot import NOMINAL, SPEC, STIFF


@pytest.fixture(scope="session")
def lot(tmp_path_factory):
    root = tmp_path_factory.mktemp("lot")
    truth = virtual.make_lot(root / "lot", 12, "maxwell", NOMINAL, scatter_pct=2.0, seed=5,
                             deviants={STIFF: {"c1_rebound": 1.3, "c2_rebound": 1.3}})
    (root / "lot" / "D0099").mkdir()
    (root / "lot" / "D0099" / "run.csv").write_text("time;force\nnot;numbers\n")
    spec = root / "spec.toml"
    spec.write_text(SPEC)
    return root, truth, spec
