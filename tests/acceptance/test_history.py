"""A damper's history in a real database (acceptance/history.py, ``--serial``/``--store`` on
``dampfit fit``, ``dampfit history``): records in time order with their parameters, two
processes writing at once lose nothing, another schema version is refused by name, and a
store of 100,000 records answers within 2 s."""
import json
import sqlite3
import subprocess
import sys
import time

import pytest

from dampfit.acceptance.history import Record, Store, StoreError
from dampfit.cli.main import main
from tests.fitting import independent as ind


def test_two_fits_of_a_damper_are_its_history(tmp_path, capsys):
    a = ind.write_campaign(tmp_path / "a", {}, seed=21)
    b = ind.write_campaign(tmp_path / "b", {"c1_rebound": 0.9 * ind.BASE["c1_rebound"]},
                           seed=22)
    store = tmp_path / "h.sqlite"
    for d in (a, b):
        assert main(["fit", str(d), "--serial", "YD-0042", "--lot", "L7", "--store",
                     str(store), "--quiet"]) == 0
    capsys.readouterr()
    assert main(["history", "YD-0042", "--store", str(store), "--json", "-"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert len(doc["records"]) == 2 and doc["records"][0]["serial"] == "YD-0042"
    with Store(store) as st:
        recs = st.history("YD-0042")
        lot = st.history(lot="L7")
    assert [r.command for r in recs] == ["fit", "fit"] and len(lot) == 2
    assert recs[0].time <= recs[1].time and recs[0].id < recs[1].id
    c1 = [r.params["c1_rebound"] for r in recs]
    assert c1[1]["value"] / c1[0]["value"] == pytest.approx(0.9, abs=0.02)
    assert c1[0]["stderr"] > 0 and c1[0]["unit"] == "N s/m"
    assert recs[0].campaign_digest != recs[1].campaign_digest
    # the schema a person queries: plain tables
    con = sqlite3.connect(store)
    assert con.execute("SELECT COUNT(*) FROM params WHERE name = 'k_s'").fetchone()[0] == 2
    assert main(["history", "NOBODY", "--store", str(store)]) == 1
    assert main(["history", "YD-0042", "--store", str(tmp_path / "none.sqlite")]) == 2
    assert main(["fit", str(a), "--store", str(store), "--quiet"]) == 2   # no --serial


WRITER = """
import sys
from dampfit.acceptance.history import Record, Store
with Store(sys.argv[1]) as st:
    for i in range(int(sys.argv[3])):
        st.add(Record(serial=f"{sys.argv[2]}-{i % 5}", time="", command="batch",
                      model="maxwell", params={"k_s": {"value": 1e7 + i, "stderr": 1e4,
                                                       "unit": "N/m"},
                                               "c": {"value": 2e5, "stderr": 1e3,
                                                     "unit": "N s/m"}}))
"""


def test_two_processes_writing_at_once_lose_nothing(tmp_path):
    store = tmp_path / "shared.sqlite"
    Store(store).close()
    procs = [subprocess.Popen([sys.executable, "-c", WRITER, str(store), who, "300"])
             for who in ("A", "B")]
    assert [p.wait(timeout=120) for p in procs] == [0, 0]
    with Store(store) as st:
        assert st.count() == 600
        for who in ("A", "B"):
            recs = [r for k in range(5) for r in st.history(f"{who}-{k}")]
            assert len(recs) == 300 and all(set(r.params) == {"k_s", "c"} for r in recs)


def test_another_schema_version_a_url_and_a_foreign_file_are_refused(tmp_path):
    """(and a server that is not there, named as such)"""
    store = tmp_path / "old.sqlite"
    Store(store).close()
    con = sqlite3.connect(store)
    con.execute("UPDATE meta SET value = '7' WHERE key = 'schema_version'")
    con.commit()
    con.close()
    with pytest.raises(StoreError, match=r"schema version 7.*version 1"):
        Store(store)
    with pytest.raises(StoreError, match="must be PostgreSQL"):
        Store("mysql://lab/dampers")
    with pytest.raises(StoreError, match="cannot reach the PostgreSQL server"):
        Store("postgresql://nobody@127.0.0.1:1/dampers")
    junk = tmp_path / "junk.sqlite"
    junk.write_bytes(b"this is not a database at all" * 100)
    with pytest.raises(StoreError, match="not a dampfit history store"):
        Store(junk)


def test_a_store_of_100000_records_answers_within_2_s(tmp_path, capsys):
    store = tmp_path / "big.sqlite"
    Store(store).close()
    con = sqlite3.connect(store)
    n = 100_000
    con.executemany("INSERT INTO records (id, serial, time, command, model) VALUES "
                    "(?, ?, ?, 'fit', 'maxwell')",
                    ((i, f"S{i % 20000:05d}", f"2026-{1 + i % 12:02d}-01T00:00:{i % 60:02d}")
                     for i in range(1, n + 1)))
    con.executemany("INSERT INTO params VALUES (?, 'k_s', ?, 1e4, 'N/m')",
                    ((i, 1e7 + i) for i in range(1, n + 1)))
    con.commit()
    con.close()
    t0 = time.perf_counter()
    assert main(["history", "S01234", "--store", str(store)]) == 0
    assert time.perf_counter() - t0 < 2.0
    assert capsys.readouterr().out.startswith("5 record(s) of damper S01234")
    assert Record(serial="x", time="t", command="fit").to_dict()["serial"] == "x"


def _lot_on(root, date: int, loss: dict | None = None) -> list:
    """Four dampers of the independent simulator, their truth scattered by 2 % (the same each
    date), measured afresh at ``date`` (new noise); ``loss`` scales one damper's parameters:
    serial -> {name: factor}."""
    import numpy as np

    rng = np.random.default_rng(70)
    keep = {"small-2hz", "large-0.3hz", "speed25-1.2hz", "speed25-2.5hz", "fast-8hz",
            "stroke-20mm"}
    tests = [s for s in ind.programme() if s.name in keep]
    truths = {}
    for k in range(4):
        serial = f"YD-{k + 1:04d}"
        truth = {n: v * float(1 + 0.02 * rng.standard_normal()) for n, v in ind.BASE.items()
                 if n.startswith("c") or n == "k_s"}
        for n, f in ((loss or {}).get(serial) or {}).items():
            truth[n] *= f
        ind.write_campaign(root / serial, truth, seed=100 * date + k, tests=tests)
        truths[serial] = truth
    return truths


@pytest.mark.slow
def test_a_batch_records_every_damper_and_flags_the_one_that_lost_damping(tmp_path, capsys):
    """Two batches of one lot on one store, months apart: the second finds the damper that
    lost 15 % of its rebound damping, to its size, and nothing in the other three; the lot's
    drift view says the same."""
    from tests.acceptance.lot import SPEC

    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    store = tmp_path / "h.sqlite"
    first = _lot_on(tmp_path / "jan", 1)
    assert main(["batch", str(tmp_path / "jan"), "--spec", str(spec), "--workers", "0",
                 "--store", str(store), "--lot", "L7", "--quiet"]) in (0, 1)
    later = _lot_on(tmp_path / "jul", 2, loss={"YD-0003": {"c1_rebound": 0.85,
                                                            "c2_rebound": 0.85}})
    assert main(["batch", str(tmp_path / "jul"), "--spec", str(spec), "--workers", "0",
                 "--store", str(store), "--lot", "L7", "--quiet"]) in (0, 1)
    out = capsys.readouterr().out
    assert "moved beyond the lot's scatter since their last record: YD-0003 (4 recorded)" in out
    import pyarrow.parquet as pq

    rows = {r["serial"]: r for r in pq.read_table(tmp_path / "jul" / "batch"
                                                  / "fleet.parquet").to_pylist()}
    assert [s for s, r in rows.items() if r["drifted"]] == ["YD-0003"]
    assert "c1_rebound -1" in rows["YD-0003"]["drift"]
    with Store(store) as st:
        assert st.count() == 8
        recs = st.history("YD-0003")
    assert [r.command for r in recs] == ["batch", "batch"] and recs[0].lot == "L7"
    c1 = [r.params["c1_rebound"]["value"] for r in recs]
    assert c1[1] / c1[0] == pytest.approx(later["YD-0003"]["c1_rebound"]
                                          / first["YD-0003"]["c1_rebound"], abs=0.02)
    assert main(["history", "--lot", "L7", "--store", str(store), "--json", "-"]) == 0
    drift = json.loads(capsys.readouterr().out)["drift"]
    by = {d["serial"]: d["changes"]["c1_rebound"]["change_pct"] for d in drift["dampers"]}
    assert by["YD-0003"] == pytest.approx(-15.0, abs=2.0)
    assert all(abs(v) < 2.0 for s, v in by.items() if s != "YD-0003")


@pytest.mark.slow
def test_two_batches_on_one_store_at_once_lose_nothing(tmp_path):
    from tests.acceptance.lot import SPEC

    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    store = tmp_path / "h.sqlite"
    Store(store).close()
    for lot in ("A", "B"):
        _lot_on(tmp_path / lot, 1 if lot == "A" else 2)
    procs = [subprocess.Popen([sys.executable, "-m", "dampfit", "batch", str(tmp_path / lot),
                               "--spec", str(spec), "--workers", "0", "--store", str(store),
                               "--lot", lot, "--quiet"], stdout=subprocess.DEVNULL)
             for lot in ("A", "B")]
    assert [p.wait(timeout=600) for p in procs] in ([0, 0], [0, 1], [1, 0], [1, 1])
    with Store(store) as st:
        assert st.count() == 8
        assert len(st.history(lot="A")) == 4 and len(st.history(lot="B")) == 4


def test_diagnose_and_accept_keep_their_results(tmp_path, capsys):
    from tests.acceptance.lot import SPEC

    camp = ind.write_campaign(tmp_path / "c", {}, seed=31,
                              tests=[s for s in ind.programme()
                                     if s.name in {"small-2hz", "speed25-1.2hz", "fast-8hz"}])
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    store = tmp_path / "h.sqlite"
    card = tmp_path / "card.json"
    assert main(["diagnose", str(camp), "--serial", "YD-9", "--store", str(store), "--card",
                 str(card), "--quiet", "--time-budget", "20"]) == 0
    assert main(["accept", str(camp), "--spec", str(spec), "--card", str(card), "--serial",
                 "YD-9", "--lot", "L1", "--store", str(store)]) in (0, 1)
    assert main(["accept", str(camp), "--spec", str(spec), "--lot", "L1"]) == 2  # no --serial
    with Store(store) as st:
        recs = st.history("YD-9")
    assert [r.command for r in recs] == ["diagnose", "accept"]
    assert recs[1].verdict in ("pass", "fail") and recs[1].params == {
        n: {"value": v["value"], "stderr": v["stderr"], "unit": v["unit"]}
        for n, v in recs[0].params.items()}
    assert recs[0].nrmse is not None and recs[0].model == recs[1].model
