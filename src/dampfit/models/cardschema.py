"""Reading and checking a damper card against its schema ``dampfit-card/1``
(docs/card-schema.md), once, where it is loaded: every command that takes a card
(simulate, export, vehicle, kstar, accept, plan, bench) gets it through
:func:`dampfit.models.card.load_card`, which calls :func:`read_card_json` and :func:`check_card`.

A card that does not match is refused with one line naming the file and the part, e.g.
``card.json: fv_table: expected an object with 'velocity_m_per_s', 'force_rebound_n' and
'force_compression_n' lists, got a string``.  What is checked:

* the text: UTF-8 JSON, an object, nested at most :data:`MAX_DEPTH` levels (Python's JSON
  parser recurses, and a card nested 100,000 levels deep would otherwise end in a
  ``RecursionError``); every number finite (``NaN``, ``Infinity`` and ``1e999`` are not
  numbers a card can hold);
* each section's type and its records' keys and types (``params``, ``measurement``,
  ``table_law``, ``fv_table``, ``kstar``, ``correlation``, ``provenance``);
* ``actuator_law`` (the command law of a model with an actuator): only with one, its kind,
  signal, units, dead band, gain and lengths (:class:`dampfit.models.actuator.ActuatorLaw`);
* against the model: ``model`` a known composition without measurement elements, every
  parameter of it given and no other, each value within its physical bounds, the measurement
  terms those of the bench chain within theirs, the table law a valid one.

Keys the schema does not name are ignored (a newer writer may add some: the schema string
changes only when an older reader would misread a card, see the schema doc).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

from dampfit.models.params import ModelError

SCHEMA = "dampfit-card/1"
MAX_DEPTH = 32          # a card written by dampfit is 5 levels deep (provenance.fit.per_test)
MAX_POINTS = 10_000     # entries of a table (table_law, fv_table, kstar)
MEASUREMENT_TERMS = {"offset": "offset", "mass": "inertia", "delay": "channel_delay"}


class CardError(ModelError):
    """A card file that cannot be read or does not describe a model."""


def kind(v) -> str:
    """What a JSON value is, in words (for 'expected ..., got ...')."""
    if v is None:
        return "null"
    if isinstance(v, bool):
        return f"{str(v).lower()} (a boolean)"
    if isinstance(v, (int, float)):
        return f"the number {v:.6g}" if isinstance(v, float) else f"the number {v}"
    if isinstance(v, str):
        return f"a string ({v[:30]!r}{'...' if len(v) > 30 else ''})" if v else \
            "an empty string"
    if isinstance(v, list):
        return f"a list of {len(v)}" if v else "an empty list"
    if isinstance(v, dict):
        return "an object"
    return type(v).__name__


class _Checker:
    def __init__(self, where: str):
        self.where = where

    def fail(self, part: str, msg: str):
        raise CardError(f"{self.where}: {part}: {msg}")

    def obj(self, v, part: str, what: str = "an object") -> dict:
        if not isinstance(v, dict):
            self.fail(part, f"expected {what}, got {kind(v)}")
        return v

    def text(self, v, part: str, optional: bool = True) -> None:
        if v is None and optional:
            return
        if not isinstance(v, str):
            self.fail(part, f"expected a string, got {kind(v)}")

    def number(self, v, part: str, optional: bool = False, positive: bool = False,
               lo: float | None = None, hi: float | None = None) -> float | None:
        if v is None and optional:
            return None
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(part, f"expected a number, got {kind(v)}")
        x = float(v)
        if positive and not x > 0:
            self.fail(part, f"expected a number > 0, got {v}")
        if (lo is not None and x < lo) or (hi is not None and x > hi):
            self.fail(part, f"{v} is outside [{-math.inf if lo is None else lo:g}, "
                            f"{math.inf if hi is None else hi:g}]")
        return x

    def numbers(self, v, part: str, n_min: int = 1, positive: bool = False,
                ascending: bool = False) -> list[float]:
        if not isinstance(v, list):
            self.fail(part, f"expected a list of numbers, got {kind(v)}")
        if len(v) < n_min:
            self.fail(part, f"expected at least {n_min} number(s), got {kind(v)}")
        if len(v) > MAX_POINTS:
            self.fail(part, f"{len(v)} entries; a card's table holds at most {MAX_POINTS}")
        out = [self.number(x, f"{part}[{i}]", positive=positive) for i, x in enumerate(v)]
        if ascending:
            for i in range(1, len(out)):
                if not out[i] > out[i - 1]:
                    self.fail(f"{part}[{i}]", f"{out[i]:g} after {out[i - 1]:g}: expected "
                                              "strictly ascending values")
        return out

    def same_length(self, part: str, lists: dict[str, list]) -> None:
        n = {k: len(v) for k, v in lists.items()}
        if len(set(n.values())) > 1:
            self.fail(part, "lists of different lengths: " + ", ".join(
                f"{k} {v}" for k, v in n.items()))


def _walk(doc, c: _Checker) -> None:
    """Depth and finiteness of everything in the document, without recursion."""
    stack = [(doc, "", 1)]
    while stack:
        v, path, depth = stack.pop()
        if depth > MAX_DEPTH:  # named by its section: the path itself is as deep
            c.fail(path.split(".")[0].split("[")[0] or "card",
                   f"nested more than {MAX_DEPTH} levels deep; a card is at most a few levels "
                   "deep")
        if isinstance(v, dict):
            stack.extend((x, f"{path}.{k}" if path else str(k), depth + 1) for k, x in v.items())
        elif isinstance(v, list):
            stack.extend((x, f"{path}[{i}]", depth + 1) for i, x in enumerate(v))
        elif isinstance(v, float) and not math.isfinite(v):
            c.fail(path, f"{v}: expected a finite number (JSON has no NaN or Infinity)")
        elif isinstance(v, int) and not isinstance(v, bool) and abs(v) > 1e300:
            c.fail(path, "a number too large for a double")


def read_card_json(path: str | Path):
    """The JSON document of a card file (an object), or a CardError naming the file."""
    p = Path(path)
    if not p.is_file():
        raise CardError(f"{p}: no such card file")
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise CardError(f"{p}: not a JSON damper card (not UTF-8 text: {exc.reason} at byte "
                        f"{exc.start})") from None
    try:
        doc = json.loads(text)
    except RecursionError:
        raise CardError(f"{p}: card: nested more than {MAX_DEPTH} levels deep; a card is at "
                        "most a few levels deep") from None
    except ValueError as exc:  # JSONDecodeError and int conversion limits
        raise CardError(f"{p}: not a JSON damper card ({exc})") from None
    if not isinstance(doc, dict) or doc.get("schema") != SCHEMA:
        raise CardError(f"{p}: not a dampfit card (expected an object with \"schema\": "
                        f"\"{SCHEMA}\")")
    return doc


def check_card(doc: dict, where: str) -> None:
    """Refuse (CardError, one line: where, the part, what was expected) a card document that
    does not match ``dampfit-card/1``."""
    from dampfit.models.compose import get_model

    c = _Checker(where)
    _walk(doc, c)
    for key in ("model", "params"):
        if key not in doc:
            c.fail(key, "missing (a card needs \"schema\", \"model\" and \"params\")")
    # -- model ---------------------------------------------------------------------------
    model_name = doc["model"]
    if not isinstance(model_name, str) or not model_name.strip():
        c.fail("model", f"expected a model name such as \"maxwell+friction\", got "
                        f"{kind(model_name)}")
    tokens = [t.strip() for t in model_name.split("+")]
    table = doc.get("table_law")
    if ("table" in tokens) != (table is not None):
        c.fail("table_law", f"model {model_name!r} has a table law but the card no table_law"
               if table is None else f"given, but model {model_name!r} has no '+table' law")
    try:
        model = get_model("+".join(t for t in tokens if t != "table"))
    except ModelError as exc:
        c.fail("model", str(exc))
    meas_el = [e.name for e in model.elements if e.role == "measurement"]
    if meas_el:
        c.fail("model", f"{model_name!r} holds the bench element {meas_el[0]!r}; bench terms "
                        "go in \"measurement\", the model is the damper's")
    # -- table law -----------------------------------------------------------------------
    if table is not None:
        c.obj(table, "table_law", "an object with 'v_m_per_s' and 'f_n' lists")
        for k in ("v_m_per_s", "f_n"):
            if k not in table:
                c.fail("table_law", f"no {k!r} list")
        v = c.numbers(table["v_m_per_s"], "table_law.v_m_per_s", 2, ascending=True)
        f = c.numbers(table["f_n"], "table_law.f_n", 2)
        c.same_length("table_law", {"v_m_per_s": v, "f_n": f})
        from dampfit.models.elements import TableLaw

        try:
            model = model.extend(TableLaw(v, f))
        except ModelError as exc:
            c.fail("table_law", str(exc))
    # -- params --------------------------------------------------------------------------
    params = c.obj(doc["params"], "params", "an object: parameter name -> {\"value\": ...}")
    for name, rec in params.items():
        part = f"params.{name}"
        if name not in model.params:
            c.fail(part, f"not a parameter of {model.name}; its parameters: "
                         f"{', '.join(model.params.names())}")
        _record(c, rec, part, model.params[name])
    missing = [n for n in model.params.names() if n not in params]
    if missing:
        c.fail("params", f"no {missing[0]!r}: a card gives every parameter of its model "
                         f"({model.name}: {', '.join(model.params.names())})")
    # -- measurement ---------------------------------------------------------------------
    meas = doc.get("measurement")
    if meas is not None:
        c.obj(meas, "measurement", "an object: bench term (offset, mass, delay) -> "
                                   "{\"value\": ...}")
        from dampfit.models.elements import element_class

        for name, rec in meas.items():
            part = f"measurement.{name}"
            if name not in MEASUREMENT_TERMS:
                c.fail(part, f"not a bench term; terms: {', '.join(MEASUREMENT_TERMS)}")
            _record(c, rec, part, element_class(MEASUREMENT_TERMS[name]).params[0])
    # -- tables --------------------------------------------------------------------------
    fv = doc.get("fv_table")
    if fv is not None:
        keys = ("velocity_m_per_s", "force_rebound_n", "force_compression_n")
        what = "an object with 'velocity_m_per_s', 'force_rebound_n' and " \
               "'force_compression_n' lists"
        c.obj(fv, "fv_table", what)
        for k in keys:
            if k not in fv:
                c.fail("fv_table", f"no {k!r}: expected {what}")
        c.same_length("fv_table", {
            "velocity_m_per_s": c.numbers(fv["velocity_m_per_s"], "fv_table.velocity_m_per_s",
                                          positive=True, ascending=True),
            "force_rebound_n": c.numbers(fv["force_rebound_n"], "fv_table.force_rebound_n"),
            "force_compression_n": c.numbers(fv["force_compression_n"],
                                             "fv_table.force_compression_n")})
        c.text(fv.get("note"), "fv_table.note")
        rng = fv.get("fitted_range_m_per_s")
        if rng is not None:
            lo_hi = c.numbers(rng, "fv_table.fitted_range_m_per_s", 2, positive=True)
            if len(lo_hi) != 2 or lo_hi[0] > lo_hi[1]:
                c.fail("fv_table.fitted_range_m_per_s", "expected [slowest, fastest] in m/s")
    ks = doc.get("kstar")
    if ks is not None:
        what = "an object with 'frequency_hz', 'k_storage_n_per_m' and 'k_loss_n_per_m' " \
               "lists and 'amplitude_m'"
        c.obj(ks, "kstar", what)
        for k in ("frequency_hz", "amplitude_m", "k_storage_n_per_m", "k_loss_n_per_m"):
            if k not in ks:
                c.fail("kstar", f"no {k!r}: expected {what}")
        c.number(ks["amplitude_m"], "kstar.amplitude_m", positive=True)
        c.same_length("kstar", {
            "frequency_hz": c.numbers(ks["frequency_hz"], "kstar.frequency_hz", positive=True),
            "k_storage_n_per_m": c.numbers(ks["k_storage_n_per_m"], "kstar.k_storage_n_per_m"),
            "k_loss_n_per_m": c.numbers(ks["k_loss_n_per_m"], "kstar.k_loss_n_per_m")})
    _check_actuator_law(c, doc, model, model_name, where)
    _check_validity(c, doc)
    _check_kstar_grid(c, doc)
    _check_correlation(c, doc, params)
    _check_provenance(c, doc)


def _check_actuator_law(c: _Checker, doc, model, model_name, where) -> None:
    """The actuator law: only with a model that has an actuator, and readable."""
    law = doc.get("actuator_law")
    if law is not None:
        if not model.has("actuator"):
            c.fail("actuator_law", f"given, but model {model_name!r} has no actuator (e.g. "
                                   "active_yaw or MODEL+actuator)")
        from dampfit.models.actuator import ActuatorLaw

        try:
            ActuatorLaw.from_dict(law)
        except ModelError as exc:  # the message names the key (actuator_law.gain ...)
            raise CardError(f"{where}: {exc}") from None

def _check_validity(c: _Checker, doc) -> None:
    """The validity envelope: [lowest, highest] pairs."""
    val = doc.get("validity")
    if val is not None:
        c.obj(val, "validity", "an object of [lowest, highest] pairs: amplitude_mm, "
                               "frequency_hz, velocity_m_per_s, temperature_c")
        for k in ("amplitude_mm", "frequency_hz", "velocity_m_per_s", "temperature_c"):
            if k in val:
                pair = c.numbers(val[k], f"validity.{k}", 2)
                if len(pair) != 2 or pair[0] > pair[1]:
                    c.fail(f"validity.{k}", "expected [lowest, highest]")

def _check_kstar_grid(c: _Checker, doc) -> None:
    """The measured complex-stiffness grid: a row per test, its numbers."""
    grid = doc.get("kstar_grid")
    if grid is not None:
        if not isinstance(grid, list):
            c.fail("kstar_grid", f"expected a list of rows, got {kind(grid)}")
        for i, row in enumerate(grid):
            c.obj(row, f"kstar_grid[{i}]", "an object per test")
            for k in ("amplitude_mm", "frequency_hz"):
                c.number(row.get(k), f"kstar_grid[{i}].{k}", positive=True)
            for k in ("storage_n_per_m", "loss_n_per_m", "model_storage_n_per_m",
                      "model_loss_n_per_m"):
                if row.get(k) is not None:
                    c.number(row[k], f"kstar_grid[{i}].{k}")

def _check_correlation(c: _Checker, doc, params) -> None:
    """The correlations: "a,b" naming two of the card's parameters, each in [-1, 1]."""
    corr = doc.get("correlation")
    if corr is not None:
        c.obj(corr, "correlation", "an object: \"a,b\" -> correlation coefficient")
        for pair, rho in corr.items():
            names = pair.split(",")
            if len(names) != 2 or not all(n in params for n in names):
                c.fail(f"correlation.{pair}", "expected a key \"a,b\" naming two parameters "
                                              "of the card")
            c.number(rho, f"correlation.{pair}", lo=-1.0, hi=1.0)

def _check_provenance(c: _Checker, doc) -> None:
    """The provenance: its texts, data files, plan and the fit's warnings."""
    prov = doc.get("provenance")
    if prov is not None:
        c.obj(prov, "provenance")
        for k in ("tool_version", "created", "method"):
            c.text(prov.get(k), f"provenance.{k}")
        data = prov.get("data")
        if data is not None:
            if not isinstance(data, list):
                c.fail("provenance.data", f"expected a list of {{file, sha256}}, got {kind(data)}")
            for i, d in enumerate(data):
                c.obj(d, f"provenance.data[{i}]", "an object {file, sha256}")
                c.text(d.get("file"), f"provenance.data[{i}].file")
                c.text(d.get("sha256"), f"provenance.data[{i}].sha256")
        plan = prov.get("plan")
        if plan is not None:
            if not isinstance(plan, list):
                c.fail("provenance.plan", f"expected a list of tests, got {kind(plan)}")
            for i, t in enumerate(plan):
                c.obj(t, f"provenance.plan[{i}]", "an object {test, amplitude_mm, "
                                                  "frequency_hz, velocity_mms}")
                c.text(t.get("test"), f"provenance.plan[{i}].test")
                for k in ("amplitude_mm", "frequency_hz", "velocity_mms"):
                    c.number(t.get(k), f"provenance.plan[{i}].{k}", optional=True, lo=0.0,
                             hi=1e9)
        fit = prov.get("fit")
        if fit is not None:
            c.obj(fit, "provenance.fit")
            w = fit.get("warnings")
            if w is not None and (not isinstance(w, list)
                                  or not all(isinstance(x, str) for x in w)):
                c.fail("provenance.fit.warnings", f"expected a list of strings, got {kind(w)}")
            wk = fit.get("warning_kinds")
            if wk is not None and (not isinstance(wk, list)
                                   or not all(isinstance(x, str) for x in wk)
                                   or (isinstance(w, list) and len(wk) != len(w))):
                c.fail("provenance.fit.warning_kinds",
                       "expected a list of strings, one per warning")


def _record(c: _Checker, rec, part: str, param) -> None:
    """A parameter record {value, unit, min, max, stderr, vary, doc} of ``param``."""
    c.obj(rec, part, "a record {\"value\": ..., \"unit\": ...}")
    if "value" not in rec:
        c.fail(part, "no \"value\"")
    v = c.number(rec["value"], f"{part}.value")
    lo = c.number(rec.get("min"), f"{part}.min", optional=True)
    hi = c.number(rec.get("max"), f"{part}.max", optional=True)
    if lo is not None and hi is not None and lo > hi:
        c.fail(part, f"min {lo:g} > max {hi:g}")
    if not (param.min <= v <= param.max) or (lo is not None and v < lo) or \
            (hi is not None and v > hi):
        c.fail(f"{part}.value", f"{param.name} = {v:g} {param.unit} is outside its physical "
                                f"bounds [{max(param.min, lo if lo is not None else param.min):g}, "
                                f"{min(param.max, hi if hi is not None else param.max):g}]")
    c.number(rec.get("stderr"), f"{part}.stderr", optional=True, lo=0.0, hi=1e300)
    for k in ("unit", "doc"):
        c.text(rec.get(k), f"{part}.{k}")
    if "vary" in rec and not isinstance(rec["vary"], bool):
        c.fail(f"{part}.vary", f"expected true or false, got {kind(rec['vary'])}")
