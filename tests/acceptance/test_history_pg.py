"""A damper's history in a PostgreSQL server (history.Store by URL): the same records, two
processes writing at once lose nothing, another schema version is refused, and the commands
take the URL as they take a file.  A throwaway server is started for the module (initdb into a
temporary folder, a Unix socket there, no TCP); skipped where PostgreSQL's server programs or
a user to run them (the server refuses root) are not on the machine."""
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from dampfit.acceptance.history import Record, Store, StoreError
from dampfit.cli.main import main
from tests.acceptance.test_history import WRITER
from tests.fitting import independent as ind


def _pg_bin() -> Path | None:
    for d in sorted(Path("/usr/lib/postgresql").glob("*/bin"), reverse=True):
        if (d / "initdb").exists() and (d / "pg_ctl").exists():
            return d
    found = shutil.which("initdb")
    return Path(found).parent if found else None


@pytest.fixture(scope="module")
def pg_url():
    pytest.importorskip("psycopg")
    bindir = _pg_bin()
    if bindir is None:
        pytest.skip("no PostgreSQL server programs (initdb, pg_ctl) on this machine")
    run_as = []
    if os.geteuid() == 0:
        # the server refuses to run as root: as the postgres user, if there is one
        if shutil.which("runuser") is None or subprocess.run(
                ["id", "postgres"], capture_output=True).returncode != 0:
            pytest.skip("running as root and no postgres user to start the server as")
        run_as = ["runuser", "-u", "postgres", "--"]
    # a folder of its own under /tmp (pytest's are private to root; the socket's path must
    # stay short)
    import tempfile

    d = Path(tempfile.mkdtemp(prefix="dampfit-pg-"))
    if run_as:
        shutil.chown(d, "postgres")
    data = d / "data"
    r = subprocess.run([*run_as, str(bindir / "initdb"), "-D", str(data), "-A", "trust", "-U",
                                 "postgres"], capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"initdb failed: {r.stderr[-300:]}")
    port = str(20000 + os.getpid() % 20000)
    r = subprocess.run([*run_as, str(bindir / "pg_ctl"), "-D", str(data), "-w", "-l",
                                 str(d / "log"), "-o",
                                 f"-k {d} -p {port} -c listen_addresses=''", "start"],
                       capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"the server did not start: {r.stderr[-300:]}")
    try:
        yield f"postgresql:///postgres?host={d}&port={port}&user=postgres"
    finally:
        subprocess.run([*run_as, str(bindir / "pg_ctl"), "-D", str(data), "-m", "immediate",
                        "stop"], capture_output=True)
        shutil.rmtree(d, ignore_errors=True)


def _clean(url: str) -> None:
    import psycopg

    with psycopg.connect(url, autocommit=True) as c:
        c.execute("DROP TABLE IF EXISTS params, records, meta")


def test_records_go_to_the_server_and_come_back_in_order(pg_url):
    _clean(pg_url)
    with Store(pg_url) as st:
        for i in range(3):
            st.add(Record(serial="YD-1", time=f"2027-0{i + 1}-01T00:00:00+00:00",
                          command="fit", model="maxwell", lot="L1",
                          params={"k_s": {"value": 1e7 * (1 + 0.01 * i), "stderr": 1e4,
                                          "unit": "N/m"}}), card="{}")
        recs = st.history("YD-1")
        assert [r.time[:7] for r in recs] == ["2027-01", "2027-02", "2027-03"]
        assert recs[2].params["k_s"] == {"value": 1.02e7, "stderr": 1e4, "unit": "N/m"}
        assert st.last("YD-1").id == recs[-1].id and st.count() == 3
        assert len(st.history(lot="L1")) == 3
    import psycopg

    with psycopg.connect(pg_url, autocommit=True) as c:
        # the schema a person queries, in double precision
        t = c.execute("SELECT data_type FROM information_schema.columns WHERE "
                      "table_name = 'params' AND column_name = 'value'").fetchone()[0]
        assert t == "double precision"
        c.execute("UPDATE meta SET value = '9' WHERE key = 'schema_version'")
    with pytest.raises(StoreError, match=r"schema version 9.*version 1"):
        Store(pg_url)
    _clean(pg_url)


def test_two_processes_writing_at_once_lose_nothing(pg_url):
    _clean(pg_url)
    procs = [subprocess.Popen([sys.executable, "-c", WRITER, pg_url, who, "200"])
             for who in ("A", "B")]
    assert [p.wait(timeout=180) for p in procs] == [0, 0]
    with Store(pg_url) as st:
        assert st.count() == 400
        for who in ("A", "B"):
            recs = [r for k in range(5) for r in st.history(f"{who}-{k}")]
            assert len(recs) == 200 and all(set(r.params) == {"k_s", "c"} for r in recs)
    _clean(pg_url)


def test_the_commands_take_the_url(pg_url, tmp_path, capsys):
    _clean(pg_url)
    tests = [s for s in ind.programme() if s.name in {"small-2hz", "speed25-1.2hz", "fast-8hz"}]
    a = ind.write_campaign(tmp_path / "a", {}, seed=51, tests=tests)
    assert main(["fit", str(a), "--serial", "YD-7", "--lot", "L2", "--store", pg_url,
                 "--quiet"]) == 0
    capsys.readouterr()
    assert main(["history", "YD-7", "--store", pg_url, "--json", "-"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert [r["command"] for r in doc["records"]] == ["fit"]
    assert doc["records"][0]["params"]["k_s"]["unit"] == "N/m"
    _clean(pg_url)
