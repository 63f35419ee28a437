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
    store = tmp_path / "old.sqlite"
    Store(store).close()
    con = sqlite3.connect(store)
    con.execute("UPDATE meta SET value = '7' WHERE key = 'schema_version'")
    con.commit()
    con.close()
    with pytest.raises(StoreError, match=r"schema version 7.*version 1"):
        Store(store)
    with pytest.raises(StoreError, match="not supported yet"):
        Store("postgresql://lab/dampers")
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
