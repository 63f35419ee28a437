"""Warnings as records (dampfit.common.notes): a sentence that is also a kind."""
import json
import pickle

from dampfit.common.notes import KINDS, Note, kind_of


def test_a_note_is_its_sentence_everywhere_a_string_goes():
    n = Note("fit.not_identified", "tau not identified by these tests")
    assert n == "tau not identified by these tests" and n.kind == "fit.not_identified"
    assert json.dumps({"warnings": [n]}) == '{"warnings": ["tau not identified by these tests"]}'
    assert f"warning: {n}" == "warning: tau not identified by these tests"
    back = pickle.loads(pickle.dumps(n))  # to and from Dask workers
    assert back == n and back.kind == n.kind
    assert n.prefixed("a.csv: ").kind == n.kind and n.prefixed("a.csv: ").startswith("a.csv: tau")
    assert n.to_dict() == {"kind": "fit.not_identified", "text": str(n)}
    assert kind_of("a plain sentence") == "other" and kind_of(n) in KINDS


def test_conditioning_warnings_carry_their_kind(tmp_path):
    """The campaign's warnings are records: code tells a sign warning from a gap by kind."""
    import numpy as np

    from dampfit.bench.condition import condition_records
    from dampfit.bench.record import RawRecord

    t = np.arange(0, 12, 1e-3)
    x = 0.01 * np.sin(2 * np.pi * 1.0 * t)
    v = np.gradient(x, t)
    f = -(2e5 * v)  # an inverted sign convention: flipped, and said so
    keep = (t < 5.5) | (t > 6.5)  # a dropout in the middle
    rec = RawRecord("bench.csv", t[keep], {"displacement": x[keep], "force": f[keep]})
    camp = condition_records([rec])
    kinds = {kind_of(w) for w in camp.warnings}
    assert "ingest.sign" in kinds and "ingest.gaps" in kinds, camp.warnings
    assert all(k in KINDS for k in kinds)


def test_a_fit_says_what_each_warning_is_about_and_the_card_keeps_it(tmp_path):
    """One test frequency: the series stiffness is not identifiable; the fit's JSON and the
    card carry the kind beside each sentence, and acceptance reads the kind, not the prose."""
    import numpy as np

    from dampfit.bench.condition import condition_records
    from dampfit.bench.record import RawRecord
    from dampfit.fitting.identify import identify
    from dampfit.models import simulate

    t = np.arange(0, 6, 1e-3)
    x = 0.005 * np.sin(2 * np.pi * 2.0 * t)
    f = simulate("maxwell", None, t, x) + np.random.default_rng(0).normal(0, 5, len(t))
    camp = condition_records([RawRecord("one.csv", t, {"displacement": x, "force": f})])
    res = identify(camp, "maxwell", progress=False)
    doc = res.to_dict()
    assert len(doc["warning_kinds"]) == len(doc["warnings"])
    assert "fit.single_frequency" in doc["warning_kinds"]
    card = res.card([])
    fit = card.provenance["fit"]
    assert fit["warning_kinds"] == [kind_of(w) for w in res.warnings]
    assert all(k in KINDS for k in fit["warning_kinds"])


def test_a_warning_the_same_for_many_files_is_said_once_with_the_count():
    from dampfit.common.notes import collapse_warnings, said_once

    w = ([f"data/run{i}.dat: no unit for time column 'column 1': assumed s" for i in range(5)]
         + ["a.csv: 3 lines dropped", "b.csv: 3 lines dropped",
            "k_s and k1 are correlated (rho = 0.99): not identified separately",
            "data/run9.dat: no unit for time column 'column 1': assumed s"])
    said = said_once(w)
    assert said[0] == ("no unit for time column 'column 1': assumed s "
                       "(6 files: data/run0.dat, data/run1.dat, ...)")
    # two files are said as they are; a sentence about no file stays where it was
    assert said[1:] == ["a.csv: 3 lines dropped", "b.csv: 3 lines dropped",
                        "k_s and k1 are correlated (rho = 0.99): not identified separately"]
    kinds = [k for _t, k in collapse_warnings(w, ["other"] * 7 + ["fit"] + ["other"])]
    assert kinds == ["ingest", "ingest", "ingest", "fit"]


def test_a_remark_the_same_at_every_operating_point_is_said_once_with_the_points():
    from dampfit.common.notes import said_once

    w = [f"at {u:g} A: beta_ratio_sp ended on its bound (1)" for u in (0, 0.25, 0.5)]
    w += ["at 0 A: k0_sp and k1 are correlated (rho = -0.998)",
          "at 0.25 A: k0_sp and k1 are correlated (rho = -0.992)",
          "at 1.98 V: c0 ended on its bound", "at 2.18 V: c0 ended on its bound"]
    assert said_once(w) == ["at 0, 0.25, 0.5 A: beta_ratio_sp ended on its bound (1)",
                            "at 0 A: k0_sp and k1 are correlated (rho = -0.998)",
                            "at 0.25 A: k0_sp and k1 are correlated (rho = -0.992)",
                            "at 1.98 V: c0 ended on its bound", "at 2.18 V: c0 ended on its bound"]
