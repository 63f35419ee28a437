"""Diagnosis of the real FSAE dyno files (../shared/real-data/fsae-dyno; skipped when absent):
the static force follows the gas pressure in the file names, one file cannot separate the gas
force from a load-cell zero (and says so), and a heat-gun run shows its thermal fade against
the temperature channel while the other heat-gun run, whose energy per cycle does not move,
is reported without one."""
import pytest

from bench.ingest import ingest
from fitting.diagnose import diagnose, diagnosis_document, temperature_trends
from fitting.identify import identify

SAME_VALVING = ["t1_1_1_18_18_s1_n10_100psi.csv", "t1_1_1_18_18_s1_n10_150psi.csv",
                "t1_1_1_18_18_s5_n10_150psi.csv", "t1_1_1_18_18_s5_n10_50psi.csv"]


@pytest.mark.slow
def test_gas_force_grows_with_the_pressure_in_the_names(real_data):
    files = [real_data / "fsae-dyno" / n for n in SAME_VALVING]
    d = diagnosis_document(diagnose(ingest(files), progress=False))
    g = d["static_force"]["gas_fit"]
    assert g is not None and g["correlation"] < -0.95
    # a gas force p A pushing the rod out: an 8 mm class FSAE damper rod
    assert 5.0 < g["rod_diameter_mm"] < 14.0
    assert abs(g["zero_error_n"]) < 10.0
    assert "grows with the gas pressure" in d["static_force"]["text"]
    # the position-linear residual left by the per-test offsets is the gas stiffness
    assert d["findings"] and d["findings"][0]["effect"] == "gas_spring"
    assert d["findings"][0]["gain"]["holdout_nrmse_after"] < \
        0.9 * d["findings"][0]["gain"]["holdout_nrmse_before"]


def test_single_file_static_force_is_not_split(real_data):
    camp = ingest([real_data / "fsae-dyno" / "t1_1_1_18_18_s5_n10_150psi.csv"])
    from fitting.diagnose import static_forces

    s = static_forces(identify(camp, "maxwell", progress=False))
    assert s["gas_fit"] is None
    assert "cannot separate" in s["text"] and "zero error" in s["text"]
    assert -80.0 < s["tests"][0]["static_force_n"] < -30.0  # 150 psi on the rod, compressive
    assert s["tests"][0]["gas_pressure_pa"] == pytest.approx(150 * 6894.757)


def test_heat_gun_runs_against_the_temperature_channel(real_data):
    hot = ingest([real_data / "fsae-dyno" / "t2_3_3_12_12_s5_n100_100psi_with_heat_gun.csv"])
    tr = temperature_trends(identify(hot, "maxwell", progress=False), everything=True)
    assert len(tr) == 1 and tr[0]["fade"]
    assert -1.0 < tr[0]["percent_per_k"] < -0.1 and tr[0]["correlation"] < -0.9
    flat = ingest([real_data / "fsae-dyno" / "t1_3_3_24_24_s5_n100_100psi_with_heat_gun.csv"])
    tr = temperature_trends(identify(flat, "maxwell", progress=False), everything=True)
    assert len(tr) == 1 and not tr[0]["fade"] and "no thermal fade" in tr[0]["text"]
