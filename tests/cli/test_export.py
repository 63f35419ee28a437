"""`dampfit export` (cli/models.py) in this process: outputs, --force, formats, bad paths."""
from tests.helpers import run_cli
from tests.models.test_exporters import card_of


def test_export_cli(tmp_path):
    card = card_of("pdyd")
    cp = tmp_path / "card.json"
    card.save(cp)

    def run(*a):
        return run_cli(["export", str(cp), *a])

    r = run("--out", str(tmp_path / "yaw.dpr"))
    assert r.returncode == 0, r.stderr
    assert "wrote dpr" in r.stdout and (tmp_path / "yaw.dpr").exists()
    r = run("--out", str(tmp_path / "yaw.dpr"))
    assert r.returncode == 2 and "--force" in r.stderr and "Traceback" not in r.stderr
    assert run("--out", str(tmp_path / "yaw.dpr"), "--force").returncode == 0
    r = run("--out", str(tmp_path / "yaw.xyz"))
    assert r.returncode == 2 and "--format" in r.stderr
    r = run("--format", "nosuch", "--out", str(tmp_path / "a"))
    assert r.returncode == 2
    r = run("--format", "csv", "--out", str(tmp_path / "tables"))
    assert r.returncode == 0 and (tmp_path / "tables" / "fv.csv").exists()
    r = run("--out", str(tmp_path / "missing" / "yaw.mo"))
    assert r.returncode == 2 and "does not exist" in r.stderr
    r = run_cli(["export", str(tmp_path / "no.json"), "--out", str(tmp_path / "a.dpr")])
    assert r.returncode == 2 and "no such card" in r.stderr
