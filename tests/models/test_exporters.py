"""Every export is executed or parsed back: the card round trip, a tiny .dpr reader, the
.subvar syntax, the Modelica text, CSV tables with pandas, and the FMU validated and run with
FMPy against `dampfit simulate` on the yaw-damper-full drive."""
import json
import re
import shutil
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pandas as pd
import pytest

from dampfit import models
from dampfit.models.card import Card, load_card
from dampfit.models.exporters import EXPORTERS, ExportError, export
from dampfit.models.exporters.helpers import fv_curve

PARAMS = {"k_s": 8e6, "c1_rebound": 280e3, "v_knee_rebound": 0.035, "c2_rebound": 22e3,
          "c1_compression": 240e3, "v_knee_compression": 0.03, "c2_compression": 18e3}
CARDS = {"maxwell": ("maxwell", {}),
         "ifsd": ("ifsd", {"t_open": 0.45, "force_ratio": 0.38}),
         "pdyd": ("pdyd", {"x_h": 0.04, "force_ratio": 0.5}),
         "lag": ("maxwell+valve_lag", {"tau_lag": 0.008}),
         # the composition the diagnosis builds on real friction dampers and car dampers
         "dry": ("maxwell+friction_asymmetry+friction_transition+backlash+gas_spring",
                 {"f_c_rebound": 900.0, "f_c_compression": 700.0, "v_eps": 0.008,
                  "play": 0.0015, "f_gas": 120.0, "k_gas": 2e3})}


def card_of(name, characterise=True):
    model, extra = CARDS[name]
    known = models.get_model(model).params
    vals = {k: v for k, v in {**PARAMS, **extra}.items() if k in known}
    return Card.from_values(model, vals, stderr={"k_s": 1e4},
                            measurement={"offset": {"value": 150.0, "unit": "N"}},
                            characterise=characterise)


def nrmse(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(b ** 2)))


def test_registry_has_every_format():
    assert set(EXPORTERS) == {"json", "dpr", "subvar", "csv", "modelica", "fmu"}
    with pytest.raises(ExportError, match="unknown export format"):
        export(card_of("maxwell", False), "xls", "/tmp/x.xls")


def read_dpr(path):
    """A tiny TeimOrbit reader: blocks, key = value pairs, the curve table, comments."""
    blocks, table, comments, cur, header = {}, [], [], None, None
    for line in path.read_text(encoding="ascii").splitlines():
        if line.startswith("$"):
            comments.append(line[1:].strip())
            continue
        s = line.strip()
        m = re.fullmatch(r"\[(\w+)\]", s)
        if m:
            cur = m.group(1)
            blocks[cur] = {}
            continue
        if cur == "CURVE":
            if s.startswith("{"):
                header = s.strip("{} ").split()
            elif s:
                table.append([float(v) for v in s.split()])
        elif s.startswith("'"):
            comments.append(s.strip("'"))
        elif "=" in s:
            k, v = (z.strip() for z in s.split("=", 1))
            blocks[cur][k] = v.strip("'")
    return blocks, header, np.array(table), comments


def test_dpr_parses_back_to_the_curve(tmp_path):
    card = card_of("maxwell")
    p = export(card, "dpr", tmp_path / "yaw.dpr")
    blocks, header, table, comments = read_dpr(p)
    assert blocks["MDI_HEADER"] == {"FILE_TYPE": "dpr", "FILE_VERSION": "4.0",
                                    "FILE_FORMAT": "ASCII"}
    assert blocks["UNITS"]["LENGTH"] == "mm" and blocks["UNITS"]["FORCE"] == "newton"
    assert header == ["vel", "force"]
    v, f = table[:, 0], table[:, 1]
    assert np.all(np.diff(v) > 0) and [0.0, 0.0] in table.tolist()
    assert np.all(f[v > 0] > 0) and np.all(f[v < 0] < 0)  # rebound positive
    vel, force = fv_curve(card)
    np.testing.assert_allclose(v, vel * 1e3, atol=1e-6)
    np.testing.assert_allclose(f, force, atol=1e-6)
    # the law: F(0.01 m/s) = c1 v below the knee
    assert np.interp(10.0, v, f) == pytest.approx(280e3 * 0.01, rel=1e-6)
    # the series stiffness cannot live in the curve: it is in the comments
    assert any("k_s = 8e+06 N/m" in c for c in comments)


def test_subvar_syntax_and_values(tmp_path):
    card = card_of("ifsd")
    p = export(card, "subvar", tmp_path / "yaw.subvar")
    lines = p.read_text(encoding="ascii").splitlines()
    assert lines[0] == "!file.version=3.5! Removing this line will make the file unreadable"
    rx = re.compile(r"^subvar\.str \(\s+\$_(\w+)\s+\) = '([^']*)'\s+! .*$")
    vals = {}
    for line in lines[1:]:
        if not line or line.startswith("!"):
            continue
        m = rx.match(line)
        assert m, line
        vals[m.group(1)] = m.group(2)
    assert float(vals["dampfit_k_series"]) == 8e6
    assert float(vals["dampfit_t_open"]) == pytest.approx(0.45)
    n = int(vals["dampfit_fv_n"])
    v = np.array([float(vals[f"dampfit_fv_v_{k:03d}"]) for k in range(1, n + 1)])
    f = np.array([float(vals[f"dampfit_fv_f_{k:03d}"]) for k in range(1, n + 1)])
    vel, force = fv_curve(card)
    np.testing.assert_allclose(v, vel, rtol=1e-9)
    np.testing.assert_allclose(f, force, rtol=1e-9)


def test_csv_tables(tmp_path):
    card = card_of("maxwell")
    out = export(card, "csv", tmp_path / "tables")
    fv = pd.read_csv(out / "fv.csv")  # no options: no comment lines
    ks = pd.read_csv(out / "kstar.csv")
    assert list(fv.columns) == ["velocity_m_per_s", "force_rebound_n", "force_compression_n"]
    assert (fv.force_rebound_n > 0).all() and (fv.force_compression_n < 0).all()
    assert ks.frequency_hz.min() == 0.5 and ks.frequency_hz.max() == 20
    # Maxwell: K' grows with frequency towards k_s
    assert np.all(np.diff(ks.k_storage_n_per_m) > 0) and ks.k_storage_n_per_m.max() < 8e6


def modelica_ok(text):
    """Structural check of a generated model: balanced brackets outside strings, one model
    whose end matches, every declaration and equation ending with ';'."""
    body = re.sub(r'"[^"]*"', '""', text)
    body = re.sub(r"//[^\n]*", "", body)
    for a, b in ("()", "{}", "[]"):
        assert body.count(a) == body.count(b), (a, b)
    name = re.match(r"model (\w+)", body).group(1)
    assert body.rstrip().endswith(f"end {name};")
    stmt = ""
    for line in body.splitlines():
        s = line.strip()
        if not s or s in ("equation", "initial equation", "protected", "algorithm", "else") or \
                s.startswith(("model ", "function ", "end ", "if ", "elseif ", "while ",
                              "when ", "elsewhen ")) or s.endswith(" then"):
            continue
        stmt += " " + s
        if stmt.count("(") == stmt.count(")") and stmt.count("{") == stmt.count("}"):
            assert stmt.rstrip().endswith(";"), stmt
            stmt = ""
    # names: every top-level declaration once, every name the equations use declared
    # (PartialCompliant gives s_rel, f, flange_a, flange_b)
    top = body.split("\nprotected", 1)[0]
    decl = re.findall(r"^  (?:parameter |discrete )?(?:Real|Integer|Boolean|"
                      r"Modelica\.Blocks\.Interfaces\.RealInput) (\w+)", top, flags=re.M)
    dupes = {n for n in decl if decl.count(n) > 1}
    assert not dupes, f"declared twice: {sorted(dupes)}"
    funcs = re.findall(r"^  function (\w+)", body, flags=re.M)
    known = set(decl) | set(funcs) | {
        "s_rel", "f", "flange_a", "flange_b", "der", "max", "min", "sqrt", "abs", "exp", "tanh",
        "if", "then", "else", "elseif", "elsewhen", "and", "or", "not", "time", "pre", "edge", "when",
        "end", "noEvent", "smooth", "sign", "initial", "reinit", "sample", "true", "false",
        "div", "size", "each", "e"}
    eqs = re.sub(r"(?<![\w.])\d+\.?\d*(?:[eE][+-]?\d+)?", " ", body.split("\nequation", 1)[1])
    eqs = re.sub(r"\bend \w+;", " ", eqs)
    unknown = set(re.findall(r"[A-Za-z_]\w*", eqs)) - known
    assert not unknown, f"used but not declared: {sorted(unknown)}"
    return name


@pytest.mark.parametrize("name", list(CARDS))
def test_modelica_model(tmp_path, name):
    card = card_of(name, characterise=False)
    p = export(card, "modelica", tmp_path / f"Yaw_{name}.mo")
    text = p.read_text()
    assert modelica_ok(text) == f"Yaw_{name}"
    assert 'parameter Real k_s(unit = "N/m") = 8000000' in text
    assert 'parameter Real c1_rebound(unit = "N.s/m") = 280000' in text
    assert "PartialCompliant" in text
    if name == "ifsd":
        assert "when abs(pre(fsd_dir)) < 0.25 and v_d > fsd_v_rev" in text and "der(fsd_s)" in text
        assert 'parameter Real t_open(unit = "s") = 0.45' in text
    if name == "pdyd":
        assert "pos_s = if pos_u <= 0" in text
    if name == "lag":
        assert "der(c_lag) =" in text and "f_damp = scale * c_lag * v_d" in text
        assert 'parameter Real lag_tau(unit = "s") = 0.008' in text


# ------------------------------------------------------------------------------- the FMU
#: the tests of the yaw-damper programme the FMU is checked on: small and fast strokes up to
#: 20 Hz, a slow large stroke that opens the FSD by-pass, the 50 mm stroke that reaches the
#: position by-pass (82 s of drive where the whole programme is 287 s: the FMU's Python-side
#: stepping costs 16 us per step)
FMU_TESTS = ("small-30mms", "large-30mms", "speed30-3hz", "fast-0.5mm-20hz", "stroke-50mm")


def _drive(seconds=None, tests=None):
    from dampfit.bench import presets
    from dampfit.bench.drive import build_drive
    from dampfit.bench.plan import Plan

    plan = presets.preset("yaw-damper-full")
    if tests is not None:
        plan = Plan("fmu-check", tuple(t for t in plan.tests if t.name in tests), pause=plan.pause)
    d = build_drive(plan, sample_rate=1000.0)
    if seconds is None:
        return d.t, d.x
    n = int(seconds * 1000) + 1
    return d.t[:n], d.x[:n]


def run_fmu_lowlevel(path, t, x, derivatives=True, start=None, inputs=None):
    """F of the FMU at t, stepped by hand: x (and any other ``inputs``, name -> series) set at
    each step's start, with their derivatives over the step when ``derivatives``."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    ud = extract(str(path))
    f = FMU2Slave(guid=md.guid, unzipDirectory=ud,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="t")
    try:
        f.instantiate()
        f.setupExperiment(startTime=t[0])
        for k, v in (start or {}).items():
            f.setReal([vr[k]], [v])
        f.enterInitializationMode()
        f.setReal([vr["x"]], [x[0]])
        f.exitInitializationMode()
        out = np.empty(len(t))
        out[0] = f.getReal([vr["F"]])[0]
        series = [x, *(inputs or {}).values()]
        refs = [vr["x"], *(vr[n] for n in (inputs or {}))]
        for k in range(len(t) - 1):
            h = t[k + 1] - t[k]
            f.setReal(refs, [u[k] for u in series])
            if derivatives:
                f.setRealInputDerivatives(refs, [1] * len(refs),
                                          [(u[k + 1] - u[k]) / h for u in series])
            f.doStep(currentCommunicationPoint=t[k], communicationStepSize=h)
            out[k + 1] = f.getReal([vr["F"]])[0]
        f.terminate()
    finally:
        f.freeInstance()
        shutil.rmtree(ud, ignore_errors=True)
    return out


needs_gcc = pytest.mark.skipif(shutil.which("gcc") is None, reason="no gcc on this machine")


@needs_gcc
@pytest.mark.slow
@pytest.mark.parametrize("name", list(CARDS))
def test_fmu_validates_and_matches_simulate(tmp_path, name):
    import fmpy
    from fmpy.validation import validate_fmu

    card = card_of(name, characterise=False)
    p = export(card, "fmu", tmp_path / f"{name}.fmu")
    assert validate_fmu(str(p)) == []
    with zipfile.ZipFile(p) as z:
        names = z.namelist()
        md = ET.fromstring(z.read("modelDescription.xml"))
    ident = md.find("CoSimulation").get("modelIdentifier")
    assert f"binaries/linux64/{ident}.so" in names and "sources/model.c" in names
    svs = {v.get("name"): v for v in md.iter("ScalarVariable")}
    assert svs["x"].get("causality") == "input" and svs["x"].find("Real").get("unit") == "m"
    assert svs["F"].get("causality") == "output" and svs["F"].find("Real").get("unit") == "N"
    for k in card.params:
        assert svs[k].get("causality") == "parameter"
        assert float(svs[k].find("Real").get("start")) == card.params[k]["value"]
    assert "offset" not in svs  # measurement terms are not exported
    t, x = _drive(tests=FMU_TESTS)
    model, values = card.build()
    ref = models.simulate(model, values, t, x)
    sig = np.zeros(len(t), dtype=[("time", float), ("x", float)])
    sig["time"], sig["x"] = t, x
    r = fmpy.simulate_fmu(str(p), start_time=t[0], stop_time=t[-1], output_interval=1e-3,
                          input=sig, output=["F"])
    F = np.interp(t, r["time"], r["F"])
    assert nrmse(F, ref) < 0.005  # 1 kHz communication, input extrapolated over a step
    # with input derivatives the FMU integrates the same linear input: the same numbers
    tt, xx = t[:60001], x[:60001]
    F2 = run_fmu_lowlevel(p, tt, xx)
    np.testing.assert_allclose(F2, ref[:60001], rtol=0, atol=1e-6 * np.abs(ref).max())


@needs_gcc
def test_fmu_parameters_can_be_changed_where_the_kernel_allows(tmp_path):
    card = card_of("maxwell", characterise=False)
    p = export(card, "fmu", tmp_path / "m.fmu")
    t, x = _drive(8.0)
    model, values = card.build()
    ref = models.simulate(model, {**values, "k_s": 4e6, "c2_rebound": 30e3}, t, x)
    got = run_fmu_lowlevel(p, t, x, start={"k_s": 4e6, "c2_rebound": 30e3})
    assert nrmse(got, ref) < 1e-9
    # a curved law is compiled into the FMU: changing its parameters is refused
    smooth = Card.from_values("maxwell+smooth_bilinear", PARAMS, characterise=False)
    q = export(smooth, "fmu", tmp_path / "s.fmu")
    from fmpy.fmi1 import FMICallException

    with pytest.raises(FMICallException):
        run_fmu_lowlevel(q, t[:10], x[:10], start={"c1_rebound": 1e5})
    ok = run_fmu_lowlevel(q, t, x, start={"k_s": 4e6})
    sm, sv = smooth.build()
    assert nrmse(ok, models.simulate(sm, {**sv, "k_s": 4e6}, t, x)) < 1e-9


@needs_gcc
def test_odd_text_cannot_break_the_c_or_the_xml(tmp_path):
    card = card_of("ifsd", characterise=False)
    evil = '"/><ScalarVariable name="x"/> */ #include <stdio.h> \\ \n\t\'; DROP ]]> &amp; ü'
    for rec in card.params.values():
        rec["doc"] = evil
        rec["unit"] = rec["unit"]
    card.provenance = {"created": evil, "tool_version": evil}
    p = export(card, "fmu", tmp_path / "evil.fmu")
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(p)) == []
    with zipfile.ZipFile(p) as z:
        md = ET.fromstring(z.read("modelDescription.xml"))
        src = z.read("sources/model.c").decode()
    names = [v.get("name") for v in md.iter("ScalarVariable")]
    assert names.count("x") == 1
    assert "#include <stdio.h> \\" not in src.replace("#include <stdio.h>\n", "")
    for fmt, suffix in (("dpr", ".dpr"), ("subvar", ".subvar"), ("modelica", ".mo")):
        text = export(card, fmt, tmp_path / f"evil{suffix}").read_text()
        assert "\t" not in text
        if fmt == "modelica":
            modelica_ok(text)
    # parameter names come from the model: a card naming another one is refused at load
    bad = tmp_path / "bad.json"
    doc = card.to_dict()
    doc["params"]['k_s"/><x y="'] = {"value": 1.0}
    bad.write_text(json.dumps(doc, default=str))
    with pytest.raises(models.ModelError):
        load_card(bad)


def test_missing_gcc_is_said_clearly(tmp_path, monkeypatch):
    import dampfit.models.exporters.fmu as fmu

    monkeypatch.setattr(fmu.shutil, "which", lambda name: None)
    with pytest.raises(ExportError, match="gcc"):
        export(card_of("maxwell", False), "fmu", tmp_path / "m.fmu")
    assert not (tmp_path / "m.fmu").exists()


