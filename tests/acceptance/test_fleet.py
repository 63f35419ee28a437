"""Whole lots of dampers (acceptance/fleet.py), in this process and on Dask: the lot of
tests/acceptance/lot.py (one damper too stiff, one broken campaign)."""
import json
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from dampfit.acceptance.fleet import run_batch
from dampfit.bench import presets, virtual

from tests.acceptance.lot import NOMINAL, SPEC, STIFF


@pytest.fixture(scope="module")
def sequential(lot, tmp_path_factory):
    """The lot in this process, without Dask: the reference table."""
    root, _, spec = lot
    out = tmp_path_factory.mktemp("seq")
    return run_batch(root / "lot", spec, out=out, workers=0, progress=False), out


def same_table(t2, t):
    assert list(t2.serial) == list(t.serial) and list(t2.verdict) == list(t.verdict)
    num = [c for c in t.columns if t[c].dtype.kind == "f" and c != "elapsed_s"]
    # (the workers run BLAS on one thread: the last digits of a standard error may differ)
    np.testing.assert_allclose(t2[num].to_numpy(float), t[num].to_numpy(float), rtol=1e-5)


@pytest.mark.slow
def test_batch_on_dask_equals_sequential_and_reruns_do_nothing(lot, sequential, tmp_path):
    root, truth, spec = lot
    seq, seq_out = sequential
    assert seq["dampers"] == 13 and seq["failed"] == 1
    t = pd.read_csv(seq_out / "fleet.csv")
    assert set(pd.read_parquet(seq_out / "fleet.parquet").columns) == set(t.columns)
    err = t[t.serial == "D0099"].iloc[0]
    assert err.verdict == "error" and "D0099" in err.error
    others = t[(t.serial != STIFF) & (t.serial != "D0099")]
    assert (others.verdict == "pass").all()
    stiff = t[t.serial == STIFF].iloc[0]
    assert stiff.verdict == "fail" and bool(stiff.outlier)
    assert "c1_rebound" in stiff.outlier_params
    assert not others.outlier.any()
    # fitted within their scatter of the truth
    assert stiff.c1_rebound == pytest.approx(truth[STIFF]["c1_rebound"], rel=0.03)
    assert (seq_out / "cards" / f"{STIFF}.json").exists()
    assert (seq_out / "report" / "report.html").exists()
    # on a local Dask cluster: the same table
    par = run_batch(root / "lot", spec, out=tmp_path / "par", workers=2, progress=False)
    assert par["where"].startswith("a local Dask cluster")
    assert par["lost_workers"] == [] and not par["cluster_ended"]
    t2 = pd.read_csv(tmp_path / "par" / "fleet.csv")
    same_table(t2, t)
    # a second run: nothing changed, no work
    again = run_batch(root / "lot", spec, out=tmp_path / "par", workers=2, progress=False)
    assert again["processed"] == 0 and again["skipped"] == 13
    assert pd.read_csv(tmp_path / "par" / "fleet.csv").equals(t2)


@pytest.mark.slow
def test_batch_on_an_existing_cluster_by_its_address(lot, tmp_path):
    from dask.distributed import LocalCluster

    import shutil

    root, _, spec = lot
    # three dampers of the lot, one of each row kind (a pass, the stiff one's fail, the broken
    # campaign's error): what this test is about is the cluster found by its address; the
    # whole lot on a cluster is test_batch_on_dask_equals_sequential_and_reruns_do_nothing
    small = tmp_path / "small"
    for serial in ("D0001", STIFF, "D0099"):
        shutil.copytree(root / "lot" / serial, small / serial)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        s = run_batch(small, spec, out=tmp_path / "ext", scheduler=cluster.scheduler_address,
                      progress=False)
    assert s["where"] == f"the Dask cluster at {cluster.scheduler_address}"
    assert s["dampers"] == 3 and s["failed"] == 1 and s["passed"] == 1


def _kill_multiprocessing_children(jsonl, stop, killed):
    """Once the first damper is written: SIGKILL every process of the batch's cluster that runs
    multiprocessing code (its worker processes and multiprocessing's resource tracker), as
    ``pkill -9 -f multiprocessing`` would; the nannies start new workers."""
    import psutil

    while not stop.is_set():
        if jsonl.is_file() and jsonl.read_text().count("\n") >= 1:
            cluster = [p for p in psutil.Process().children()
                       if "dampfit.acceptance.fleet --cluster" in " ".join(p.cmdline())]
            for p in cluster[0].children(recursive=True):
                try:
                    if "multiprocessing" in " ".join(p.cmdline()):
                        p.kill()
                        killed.append(p.pid)
                except psutil.Error:
                    pass
            return
        stop.wait(0.05)


@pytest.mark.slow
def test_a_batch_that_loses_its_workers_says_so_in_one_line(lot, sequential, tmp_path, capfd):
    """The workers and the resource tracker killed mid-batch: the table is the sequential
    one, and the user sees one line (the tracker, relaunched, prints a KeyError traceback for
    every semaphore it no longer knows: they go to the cluster's log, not to the terminal)."""
    import threading

    from dampfit.cli.main import main

    root, _, spec = lot
    out = tmp_path / "b"
    stop, killed = threading.Event(), []
    th = threading.Thread(target=_kill_multiprocessing_children,
                          args=(out / "fleet.jsonl", stop, killed))
    th.start()
    try:
        code = main(["batch", str(root / "lot"), "--spec", str(spec), "--out", str(out),
                     "--workers", "2", "--quiet"])
    finally:
        stop.set()
        th.join()
    cap = capfd.readouterr()
    assert len(killed) >= 3, killed  # two workers and the tracker
    assert code == 1  # the stiff damper fails, the broken one is an error row: as without Dask
    lines = cap.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("warning: 2 Dask workers lost mid-batch "
                                                   "(killed or crashed): "), cap.err
    assert "ran again on the other workers" in lines[0] and str(out / "dask.log") in lines[0]
    assert "Traceback" not in cap.err + cap.out and "KeyError" not in cap.err
    assert "KeyError" in (out / "dask.log").read_text()  # where they went
    same_table(pd.read_csv(out / "fleet.csv"), pd.read_csv(sequential[1] / "fleet.csv"))


def kills_its_worker(serial, path, spec_text, model, digest, rig_text=""):
    """A damper whose processing kills its worker, every time (a crash in compiled code)."""
    import os
    import signal

    from dampfit.acceptance.fleet import process_damper

    if serial == "D0002":
        os.kill(os.getpid(), signal.SIGKILL)
    return process_damper(serial, path, spec_text, model, digest, rig_text)


@pytest.mark.slow
def test_a_damper_that_kills_every_worker_is_an_error_row(lot, tmp_path, monkeypatch):
    import shutil

    import dampfit.acceptance.fleet as B

    root, _, spec = lot
    small = tmp_path / "small"
    for serial in ("D0001", "D0002", "D0003"):
        shutil.copytree(root / "lot" / serial, small / serial)
    # the scheduler (in the cluster's process, which inherits the environment) gives a task up
    # after one worker died running it, and gives each worker one task at a time (so that
    # only that one dies with it)
    monkeypatch.setenv("DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES", "0")
    monkeypatch.setenv("DASK_DISTRIBUTED__SCHEDULER__WORKER_SATURATION", "1.0")
    monkeypatch.setattr(B, "process_damper", kills_its_worker)
    s = run_batch(small, spec, out=tmp_path / "o", workers=2, progress=False)
    t = pd.read_csv(tmp_path / "o" / "fleet.csv").set_index("serial")
    assert s["failed"] == 1 and t.loc["D0002", "verdict"] == "error"
    assert t.loc["D0002", "error"].startswith("KilledWorker")
    assert (t.loc[["D0001", "D0003"], "verdict"] == "pass").all()
    assert [w["dampers"] for w in s["lost_workers"]] == [["D0002"]]
    # no hash: a re-run tries it again (its worker may have died of something else)
    rows = [json.loads(x) for x in (tmp_path / "o" / "fleet.jsonl").read_text().splitlines()]
    assert [r["hash"] is None for r in rows if r["serial"] == "D0002"] == [True]


def test_a_lot_measured_on_a_compliant_rig_is_fitted_with_the_rig_file(tmp_path):
    """Three dampers measured on an 80 MN/m rig with a 1 ms delay: the batch with the rig
    file gives each its own series stiffness (within 5 %), without it the rig's and the
    damper's together; the rig file is part of each damper's input hash."""
    from dampfit.bench.rig import Rig, save_rig

    plan = replace(presets.preset("en13802-routine"), sample_rate=500.0)
    truth = virtual.make_lot(tmp_path / "lot", 3, "maxwell", NOMINAL, scatter_pct=2.0, seed=9,
                             plan=plan, rig={"rig_stiffness": 80e6, "delay": 1e-3})
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    rig = save_rig(Rig(stiffness=80e6, delay=1e-3), tmp_path / "rig.toml")
    rows = {}
    for label, kw in (("as read", {}), ("rig out", {"rig": rig})):
        out = tmp_path / label.replace(" ", "_")
        s = run_batch(tmp_path / "lot", spec, out=out, workers=0, progress=False, **kw)
        assert s["processed"] == 3
        rows[label] = {r["serial"]: r for r in map(json.loads, (out / "fleet.jsonl").open())}
    for serial, t in truth.items():
        assert rows["rig out"][serial]["k_s"] == pytest.approx(t["k_s"], rel=0.05)
        assert rows["as read"][serial]["k_s"] < 0.92 * t["k_s"]
        assert rows["as read"][serial]["hash"] != rows["rig out"][serial]["hash"]
