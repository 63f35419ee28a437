"""The Labcontrol (UTFPR) MR damper data (../shared/real-data/labcontrol-mr, README there):
constant-voltage shaking-table tests, the voltage only in the file names, a load-cell offset
of 100-170 N, mid-position drift up to 6 mm, rest at the start, strokes that are not sines
(their two half-cycles differ by about 12 % in duration: the half-cycle tolerance is widened
to 15 %).  Fitted per voltage level with the Bingham and the Bouc-Wen model; skips without
the folder."""
import numpy as np
import pytest

from dampfit.bench.condition import ConditionOptions
from dampfit.bench.ingest import IngestOptions, ingest
from dampfit.fitting.bycontrol import fit_by_control

FILES = ["mr_0.00V_ensaio1.1_pp24.4mm_f0.840Hz.csv", "mr_0.00V_ensaio5.1_pp18.3mm_f0.971Hz.csv",
         "mr_0.87V_ensaio.vali.1_pp23.4mm_f0.840Hz.csv", "mr_0.87V_ensaio4.2.2_pp26.9mm_f0.541Hz.csv",
         "mr_1.98V_ensaio.B.1_pp19.2mm_f0.847Hz.csv", "mr_1.98V_ensaio.B.5_pp13.5mm_f0.980Hz.csv",
         "mr_2.18V_ensaio.vali.A.1_pp15.8mm_f0.840Hz.csv",
         "mr_2.18V_ensaio.vali.A.2_pp12.7mm_f0.943Hz.csv",
         "mr_3.21V_ensaio.A.1_pp17.2mm_f0.840Hz.csv", "mr_3.21V_ensaio.A.4_pp13.4mm_f0.935Hz.csv"]
LEVELS = [0.0, 0.87, 1.98, 2.18, 3.21]


@pytest.fixture(scope="module")
def camp():
    from tests.helpers import REAL_DATA

    folder = REAL_DATA / "labcontrol-mr"
    if not folder.is_dir():
        pytest.skip("../shared/real-data/labcontrol-mr is absent")
    opts = IngestOptions(condition=ConditionOptions(tolerance=0.15, amplitude_tolerance=0.08))
    return ingest([folder / f for f in FILES], opts)


@pytest.mark.slow
def test_bingham_and_bouc_wen_against_the_voltage(camp):
    assert {round(t.control.value, 2) for t in camp.tests} == set(LEVELS)
    assert all(t.control.source.startswith("file name") for t in camp.tests)
    bing = fit_by_control(camp, "bingham", order=2)
    bw = fit_by_control(camp, "bouc_wen", order=2)
    assert [round(g.value, 2) for g in bing.groups] == LEVELS
    fc = [g.result.values["f_c"] for g in bing.groups]
    c0 = [g.result.values["c0"] for g in bing.groups]
    # the yield force and the post-yield damping rise with the voltage: strictly over the
    # identification series (0, 0.87, 1.98, 3.21 V); the validation series at 2.18 V (another
    # session) sits within two standard errors of monotonic
    ident = [0, 1, 2, 4]
    assert np.all(np.diff([fc[i] for i in ident]) > 0) and np.all(np.diff(c0) > 0)
    se = [g.result.stderr["f_c"] for g in bing.groups]
    assert all(fc[i + 1] - fc[i] > -2 * np.hypot(se[i], se[i + 1]) for i in range(4))
    assert 20 < fc[0] < 100 and fc[-1] > 4 * fc[0]
    assert c0[-1] > 5 * c0[0]
    # the offsets (100-170 N in the README) are taken by the per-test offsets
    offs = [v for g in bing.groups for v in g.result.offsets.values()]
    assert 60 < np.median(offs) < 200
    # Bouc-Wen meets the loops better than Bingham at every level (pre-yield hysteresis)
    for gb, gw in zip(bing.groups, bw.groups):
        assert gw.nrmse < gb.nrmse, (gb.value, gb.nrmse, gw.nrmse)
    print("\nV      Bingham f_c [N]  c0 [N s/m]  NRMSE   Bouc-Wen NRMSE  F_y [N]")
    for gb, gw in zip(bing.groups, bw.groups):
        v = gw.result.values
        fy = (1 - v["alpha_bw"]) * v["k_bw"] / (v["beta_bw"] * (1 + v["gamma_ratio_bw"]))
        print(f"{gb.value:4.2f}  {gb.result.values['f_c']:14.1f}  {gb.result.values['c0']:10.0f}"
              f"  {100 * gb.nrmse:5.1f}%  {100 * gw.nrmse:13.1f}%  {fy:7.1f}")
