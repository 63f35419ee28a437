"""Diagnosis of the real FSAE dyno files (../shared/real-data/fsae-dyno; skipped when absent):
the static force follows the gas pressure in the file names, one file cannot separate the gas
force from a load-cell zero (and says so), and a heat-gun run shows its thermal fade against
the temperature channel while the other heat-gun run, whose energy per cycle does not move,
is reported without one."""
import copy
import functools
import itertools
import time

import pytest

from dampfit.bench.ingest import IngestOptions, ingest
from dampfit.fitting.diagnosis import diagnose, diagnosis_document, temperature_trends
from dampfit.fitting.identify import identify


@functools.cache
def _diagnosed(files: tuple, keep_cycles: int | None = None) -> tuple[dict, float]:
    """The diagnosis document of ``files`` (and its time [s]), made once per test run: two
    tests that ask about the same campaign read the same diagnosis (it is deterministic)."""
    opts = IngestOptions()
    if keep_cycles is not None:
        opts.condition.keep_cycles = keep_cycles
    t0 = time.perf_counter()
    d = diagnosis_document(diagnose(ingest(list(files), opts), progress=False))
    return d, time.perf_counter() - t0


def diagnosed(files, keep_cycles: int | None = None) -> tuple[dict, float]:
    """A copy of :func:`_diagnosed`'s document, with its time."""
    d, el = _diagnosed(tuple(files), keep_cycles)
    return copy.deepcopy(d), el

SAME_VALVING = ["t1_1_1_18_18_s1_n10_100psi.csv", "t1_1_1_18_18_s1_n10_150psi.csv",
                "t1_1_1_18_18_s5_n10_150psi.csv", "t1_1_1_18_18_s5_n10_50psi.csv"]


@pytest.mark.slow
def test_gas_force_grows_with_the_pressure_in_the_names(real_data):
    d, _ = diagnosed(real_data / "fsae-dyno" / n for n in SAME_VALVING)
    g = d["static_force"]["gas_fit"]
    assert g is not None and g["correlation"] < -0.95
    # a gas force p A pushing the rod out: an 8 mm class FSAE damper rod
    assert 5.0 < g["rod_diameter_mm"] < 14.0
    assert abs(g["zero_error_n"]) < 10.0
    assert "grows with the gas pressure" in d["static_force"]["text"]
    # the position-linear residual left by the per-test offsets is the gas stiffness
    gas = [f for f in d["findings"] if f["effect"] == "gas_spring"]
    assert gas, [f["effect"] for f in d["findings"]]
    assert gas[0]["gain"]["holdout_nrmse_after"] < 0.9 * gas[0]["gain"]["holdout_nrmse_before"]
    # the base law's 30 N step at v = 0 is the seal friction, found as such (tens of newtons)
    fr = [f for f in d["findings"] if f["effect"] == "friction"]
    assert fr and 10.0 < fr[0]["params"]["f_c"]["value"] < 40.0
    assert "beside a viscous law" in d["device"]["summary"]


def test_single_file_static_force_is_not_split(real_data):
    camp = ingest([real_data / "fsae-dyno" / "t1_1_1_18_18_s5_n10_150psi.csv"])
    from dampfit.fitting.diagnosis import static_forces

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


@pytest.mark.slow
@pytest.mark.parametrize("name, fades", [
    ("t2_3_3_12_12_s5_n100_100psi_with_heat_gun.csv", True),
    ("t1_3_3_24_24_s5_n100_100psi_with_heat_gun.csv", False)], ids=["t2-fades", "t1-heats"])
def test_heat_gun_fade_is_a_finding_and_the_story_holds_together(real_data, name, fades):
    """The temperature channel is independent evidence: the heat-gun run t2 whose energy per
    cycle falls with it gets thermal_fade as a finding, kappa as the channel says (0.1-1 %/K)
    and a held-out gain; the heat-gun run t1, which heats without fading, gets none; a cause
    the description names is a finding or rejected with its measured gain; in 90 s."""
    import time

    t0 = time.perf_counter()
    d = diagnosis_document(diagnose(ingest([real_data / "fsae-dyno" / name]), progress=False))
    # about 45 s here: a guard against the blow-ups of stiff or odd data (minutes), with
    # room for a slower machine
    assert time.perf_counter() - t0 < 90.0
    fade = [f for f in d["findings"] if f["effect"] == "thermal_fade"]
    if fades:
        assert fade, [f["effect"] for f in d["findings"]]
        kappa = fade[0]["params"]["kappa"]["value"]
        assert 1e-3 < kappa < 1e-2
        assert fade[0]["gain"]["holdout_nrmse_after"] < fade[0]["gain"]["holdout_nrmse_before"]
        assert "corroborated" in fade[0]["evidence"]
    else:
        assert not fade
    # every cause named in "what is wrong" is a finding or rejected with its gain
    named = {"thermal_fade" for w in d["wrong"] if w.get("fade")}
    named |= {"friction" for w in d["wrong"] if "law_step" in w}
    decided = {f["effect"] for f in d["findings"]} | {r["effect"] for r in d["rejected"]}
    assert named <= decided
    assert all("holdout_nrmse_after" in r for r in d["rejected"])


@pytest.mark.slow
def test_four_pressure_group_is_explained_or_says_where_it_is_not(real_data):
    d, _ = diagnosed(real_data / "fsae-dyno" / n for n in SAME_VALVING)
    if d["final_metrics"]["holdout_nrmse"] > 0.05:
        u = d["unexplained"]
        assert u and "% of the residual is in" in u and "F-v plane" in u
    # the fitted base law imitates seal friction with a step at v = 0: said, and tried
    assert any("law_step" in w for w in d["wrong"])
    assert "friction" in {f["effect"] for f in d["findings"]} | {r["effect"] for r in d["rejected"]}
    # the F-v hysteresis the description names: the valve lag is a finding or rejected with
    # its measured gain
    assert any("hysteresis" in w for w in d["wrong"])
    lag = [r for r in d["rejected"] if r["effect"] == "valve_lag"]
    assert lag or "valve_lag" in {f["effect"] for f in d["findings"]}
    assert not lag or lag[0]["in_sample_gain"] is not None or lag[0]["holdout_gain"] is not None


# ---- the banded friction damper with free play (../shared/real-data/brfd-2022) -------------
def _brfd(real_data, name):
    """Diagnose one BRFD file the way the command does (inch and kip read from the header,
    a settle cycle evaluated rather than leave a single cycle); the document and its time."""
    return diagnosed([real_data / "brfd-2022" / name], keep_cycles=2)


def _level(d):
    p = d["final_params"]
    if "fc_lg" in p:     # the friction family's own model (LuGre) kept: its sliding level
        if "fc_lg_compression" in p:
            return 0.5 * (p["fc_lg"]["value"] + p["fc_lg_compression"]["value"])
        return p["fc_lg"]["value"]
    if "f_c_rebound" in p:
        return 0.5 * (p["f_c_rebound"]["value"] + p["f_c_compression"]["value"])
    return p["f_c"]["value"]


@pytest.mark.slow
@pytest.mark.parametrize("freq", ["1Hz", "0.5Hz"])
def test_friction_damper_is_named_friction_first_rising_with_tension(real_data, freq):
    """A band brake turned by the stroke, not a hydraulic damper, at each of the six band
    tensions: the base law turns into a step (said), friction replaces it first (its held-out
    gain measured against the law without the step) and the free play follows, the device is named
    'not a hydraulic damper' with its friction and play, the friction level rises with the
    band tension, and each diagnosis takes well under a minute."""
    levels, plays, named_device = [], [], []
    for tension in (20, 22, 25, 35, 70, 80):
        d, el = _brfd(real_data, f"{freq}{tension}lbtension.csv")
        effects = [f["effect"] for f in d["findings"]]
        # either route of a friction device: friction first on the hydraulic base whose law
        # turned into a step, or the friction family's own model (LuGre through a free play,
        # its friction and play in the model itself), kept for predicting better
        lugre = d["final_model"].startswith("lugre")
        if lugre:
            assert d["device"]["family"] == "friction" and "is kept" in d["device"]["why"]
            assert "a step of force" in d["device"]["why"]
            effects = ["friction", "backlash", *effects]
        else:
            assert effects[0] == "friction", effects
            assert any("law_step" in w for w in d["wrong"])
        said = d["device"]["summary"]
        if said.startswith("not a hydraulic damper") and "no viscous law" in said:
            named_device.append(tension)
        if tension in (20, 35, 80):  # as strict as before at the tensions it always covered
            assert "backlash" in effects[:3], (tension, effects)
            assert tension in named_device, (tension, d["device"]["summary"])
        if "backlash" in effects[:3]:
            # free play of 1-2.5 mm either side (the loops show a zero-force plateau of 3-4 mm)
            assert 1.0e-3 < d["final_params"]["play_lg" if lugre else "play"]["value"] < 2.5e-3
            plays.append(tension)
        # no valve or oil effect on a device whose dashpot law carries nothing
        assert not {"fsd_bypass", "position_bypass", "thermal_fade"} & set(effects)
        # better than the base law, on the held-out cycles; at 1 Hz and 22 lb there is no
        # such gain measured alike (docs/diagnosis.md, "Held-out starts": 19.1 against 19.2 %),
        # and the cold base figure lies anywhere in 19.1-20.3 % with the optimiser's path
        # (numpy 2.4.6: 19.15 %): there the diagnosis must say the gain is not shown
        if (freq, tension) == ("1Hz", 22):
            assert "diagnosis.holdout_alike" in d["warning_kinds"]
        else:
            # (the hydraulic law's own figure: with LuGre kept the base is LuGre's)
            law = (d["device"]["families"][0] if lugre else d["base_metrics"])["holdout_nrmse"]
            assert d["final_metrics"]["holdout_nrmse"] < 0.95 * law
        if d["final_metrics"]["holdout_nrmse"] > 0.05:
            assert d["unexplained"] and "F-v plane" in d["unexplained"]
        assert el < 30.0
        levels.append(_level(d))
    # 20 lb: 3-6 kN, 80 lb: 10-15 kN (the plateaus of the loops); every tension above the
    # one below it
    assert 3e3 < levels[0] < 6e3 and 10e3 < levels[-1] < 15e3
    assert all(a < b for a, b in itertools.pairwise(levels)), levels
    # the play is found beside the friction at five tensions of six at least (at 1 Hz and
    # 22 lb the fit puts the play to zero: its force trades with a 2 kN load-cell offset)
    assert len(plays) >= 5, plays
    # and the device named for what it is (at 1 Hz, 22 lb the law keeps 2.3 kN beside the
    # friction, and 'beside a viscous law' is said instead)
    assert len(named_device) >= 5, named_device


def test_friction_damper_rebound_and_compression_levels(real_data):
    """1 Hz, 35 lb: the plateaus sit at about +10.8 and -9.8 kN in the raw force, and the free
    play's zero-force plateau at about -0.5 kN: friction 11 kN in rebound, 9 kN in
    compression, the load-cell zero -0.5 kN."""
    d, _ = _brfd(real_data, "1Hz35lbtension.csv")
    p = d["final_params"]
    assert p["f_c_rebound"]["value"] == pytest.approx(10.8e3, rel=0.08)
    assert p["f_c_compression"]["value"] == pytest.approx(8.8e3, rel=0.08)
    assert p["offset[1Hz35lbtension]"]["value"] == pytest.approx(-470.0, abs=200.0)
    assert "in rebound" in d["device"]["summary"] and "in compression" in d["device"]["summary"]


@pytest.mark.slow
def test_all_friction_damper_files_together_are_not_one_damper(real_data):
    """Twelve band tensions in one campaign: no single friction level fits them, and the
    diagnosis says so instead of settling on a compromise card."""
    d = diagnosis_document(diagnose(ingest([real_data / "brfd-2022"]), progress=False))
    assert d["unexplained"] and "do not share one damper" in d["unexplained"]
    assert "lbtension" in d["unexplained"]


@pytest.mark.slow
def test_a_gain_that_vanishes_measured_alike_is_said(real_data):
    """docs/diagnosis.md, "Held-out starts": with the leak-free judge every model's folds are
    fitted from their own training cycles, so the base is measured alike by construction (its
    cold figure).  At 1 Hz and 22 lb the base predicts the held-out cycle as well as the final
    friction model (19.15 against 19.21 %), and the diagnosis says so in a warning of its own
    kind; at 35 lb (15.6 against 13.1 %) the gain stands and it says nothing."""
    d, _ = _brfd(real_data, "1Hz22lbtension.csv")
    b = d["base_metrics"]
    assert b["holdout_nrmse_alike"] == b["holdout_nrmse"]
    assert d["findings"] and d["final_metrics"]["holdout_nrmse"] > 0.9 * b["holdout_nrmse_alike"]
    assert "diagnosis.holdout_alike" in d["warning_kinds"]
    said = [w for w in d["warnings"] if w.startswith("measured alike")]
    assert len(said) == 1 and "not shown to predict unseen cycles" in said[0]
    d, _ = _brfd(real_data, "1Hz35lbtension.csv")
    b = d["base_metrics"]
    assert d["final_metrics"]["holdout_nrmse"] < 0.9 * b["holdout_nrmse_alike"]
    assert "diagnosis.holdout_alike" not in d["warning_kinds"]
