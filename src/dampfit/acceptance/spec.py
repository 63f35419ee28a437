"""Acceptance of a damper against a purchaser's specification (EN 13802 style).

A specification (TOML, units in the key names; docs/spec.md) holds characteristic points —
peak velocity, optional stroke, nominal rebound and compression force, a tolerance in % with an
absolute floor — optional dynamic-stiffness points (frequency, amplitude, |K*| and loss angle
bands, or K' and K''), optional limits on the fitted card's parameters, and the test
temperature with its band.

Measured values are the conditioned tests' characteristic values as ``dampfit ingest`` prints
them (the median force where the piston passes mid-stroke, per direction: EN 13802's reading at
peak velocity; first-harmonic K', K'' and loss angle).  A point no test matches may be taken
from a damper card's simulation — always marked ``"source": "simulated"``; without a card it
is ``"untested"`` and fails.
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dampfit.bench.campaign import Campaign
from dampfit.bench.plan import PlanError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

V_MATCH = 0.05        # a test matches a point within 5 % in peak velocity ...
A_MATCH = 0.10        # ... and 10 % in stroke (when the point gives one)
F_MATCH = 0.05        # stiffness points: 5 % in frequency, 10 % in amplitude
DEFAULT_STROKE_MM = 25.0  # stroke of a simulated point that gives none


class SpecError(PlanError):
    """A specification file that cannot be used (file, key and what was expected)."""


@dataclass(frozen=True)
class Point:
    velocity: float                 # m/s
    stroke: float | None            # m (amplitude); None: any
    rebound: float | None           # N (nominal, positive)
    compression: float | None       # N (magnitude)
    tolerance_pct: float
    floor: float                    # N


@dataclass(frozen=True)
class StiffnessPoint:
    frequency: float                # Hz
    amplitude: float                # m
    kstar: float | None = None      # |K*| N/m
    kstar_tol_pct: float = 20.0
    loss_angle: float | None = None  # deg
    loss_angle_tol: float = 10.0    # deg
    k_storage: float | None = None
    k_loss: float | None = None


@dataclass(frozen=True)
class Spec:
    name: str
    points: tuple[Point, ...]
    stiffness: tuple[StiffnessPoint, ...] = ()
    card_limits: dict = field(default_factory=dict)   # param -> (min, max) SI
    temperature: float | None = None                  # K
    temperature_band: float = 5.0                     # K
    source: str = ""


def _show(v) -> str:
    """A TOML value in a message: short, whatever it is."""
    if isinstance(v, bool):
        return f"{str(v).lower()} (a boolean)"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return repr(v[:30]) + ("..." if len(v) > 30 else "") + " (a string)"
    if isinstance(v, list):
        return f"an array of {len(v)}"
    if isinstance(v, dict):
        return "a table"
    return f"a {type(v).__name__}"  # TOML dates and times


# the largest value a key may take: beyond anything a damper bench tests (docs/spec.md)
_MAX = {"velocity_mms": 20e3, "stroke_mm": 2e3, "rebound_kn": 1e4, "compression_kn": 1e4,
        "tolerance_pct": 1e3, "tolerance_floor_kn": 1e4, "frequency_hz": 1e3,
        "amplitude_mm": 2e3, "kstar_kn_per_mm": 1e6, "k_storage_kn_per_mm": 1e6,
        "k_loss_kn_per_mm": 1e6, "kstar_tolerance_pct": 1e3, "loss_angle_deg": 90.0,
        "loss_angle_tolerance_deg": 90.0, "nominal_c": 1e3, "band_k": 1e3}


def _num(where, table, key, required=True, default=None, positive=True, above=None):
    if key not in table:
        if required:
            raise SpecError(f"{where}: missing {key}")
        return default
    v = table[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise SpecError(f"{where}: {key} = {_show(v)}: expected a number")
    if not math.isfinite(v):
        raise SpecError(f"{where}: {key} = {v}: expected a finite number")
    if positive and v <= 0:
        raise SpecError(f"{where}: {key} = {v}: must be positive")
    if above is not None and v <= above:
        raise SpecError(f"{where}: {key} = {v}: must be above {above:g}")
    if key in _MAX and v > _MAX[key]:
        raise SpecError(f"{where}: {key} = {v}: more than {_MAX[key]:g}, beyond any damper "
                        "test")
    return float(v)


_TOP_KEYS = {"name", "temperature", "point", "stiffness", "card"}
_TEMP_KEYS = {"nominal_c", "band_k"}
_POINT_KEYS = {"velocity_mms", "stroke_mm", "rebound_kn", "compression_kn", "tolerance_pct",
               "tolerance_floor_kn"}
_STIFF_KEYS = {"frequency_hz", "amplitude_mm", "kstar_kn_per_mm", "kstar_tolerance_pct",
               "loss_angle_deg", "loss_angle_tolerance_deg", "k_storage_kn_per_mm",
               "k_loss_kn_per_mm"}


def _unknown(where: str, table: dict, keys: set) -> None:
    bad = set(table) - keys
    if bad:
        raise SpecError(f"{where}: unknown key {sorted(bad)[0]!r}; keys: "
                        f"{', '.join(sorted(keys))}")


def _table(p: Path, doc: dict, name: str, keys: set) -> dict:
    """The [name] table (empty when absent), refusing keys it does not know."""
    t = doc.get(name, {})
    if not isinstance(t, dict):
        raise SpecError(f"{p}: {name} = {_show(t)}: expected a [{name}] table")
    if keys:
        _unknown(f"{p}: [{name}]", t, keys)
    return t


def _tables(p: Path, doc: dict, name: str, keys: set):
    """(where, table) of each [[name]], refusing keys it does not know."""
    ts = doc.get(name, [])
    if not isinstance(ts, list):
        raise SpecError(f"{p}: {name} = {_show(ts)}: expected [[{name}]] tables")
    for i, t in enumerate(ts, 1):
        where = f"{p}: [[{name}]] {i}"
        if not isinstance(t, dict):
            raise SpecError(f"{where}: {_show(t)}: expected a table of keys")
        _unknown(where, t, keys)
        yield where, t


def load_spec(path) -> Spec:
    """The specification in ``path`` (docs/spec.md), or a SpecError naming the file, the
    table and the key: not TOML, nested too deep, an unknown key, a value that is not a
    finite number where one is expected, a band that is empty."""
    p = Path(path)
    if not p.is_file():
        raise SpecError(f"{p}: no such specification file")
    try:
        doc = tomllib.loads(p.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise SpecError(f"{p}: not valid TOML ({exc})") from None
    except RecursionError:  # the TOML parser recurses into nested arrays and tables
        raise SpecError(f"{p}: not a specification: arrays or tables nested too deeply") \
            from None
    _unknown(str(p), doc, _TOP_KEYS)
    name = doc.get("name", p.stem)
    if not isinstance(name, str):
        raise SpecError(f"{p}: name = {_show(name)}: expected a string")
    pts = []
    for where, t in _tables(p, doc, "point", _POINT_KEYS):
        reb = _num(where, t, "rebound_kn", False)
        com = _num(where, t, "compression_kn", False)
        if reb is None and com is None:
            raise SpecError(f"{where}: needs rebound_kn or compression_kn")
        stroke = _num(where, t, "stroke_mm", False)
        floor = _num(where, t, "tolerance_floor_kn", False, 0.0, positive=False)
        if floor < 0:
            raise SpecError(f"{where}: tolerance_floor_kn = {floor:g}: must be 0 or more")
        pts.append(Point(_num(where, t, "velocity_mms") * 1e-3,
                         None if stroke is None else stroke * 1e-3,
                         None if reb is None else reb * 1e3, None if com is None else com * 1e3,
                         _num(where, t, "tolerance_pct", False, 10.0),
                         floor * 1e3))
    stiff = []
    for where, t in _tables(p, doc, "stiffness", _STIFF_KEYS):
        k = _num(where, t, "kstar_kn_per_mm", False)
        ks = _num(where, t, "k_storage_kn_per_mm", False)
        kl = _num(where, t, "k_loss_kn_per_mm", False)
        la = _num(where, t, "loss_angle_deg", False)
        if k is None and ks is None and kl is None and la is None:
            raise SpecError(f"{where}: needs kstar_kn_per_mm, loss_angle_deg, "
                            "k_storage_kn_per_mm or k_loss_kn_per_mm")
        stiff.append(StiffnessPoint(_num(where, t, "frequency_hz"),
                                    _num(where, t, "amplitude_mm") * 1e-3,
                                    None if k is None else k * 1e6,
                                    _num(where, t, "kstar_tolerance_pct", False, 20.0), la,
                                    _num(where, t, "loss_angle_tolerance_deg", False, 10.0),
                                    None if ks is None else ks * 1e6,
                                    None if kl is None else kl * 1e6))
    if not pts and not stiff:
        raise SpecError(f"{p}: no [[point]] and no [[stiffness]]: nothing to accept against")
    limits = {}
    card = _table(p, doc, "card", set())
    for key in card:
        for suffix in ("_min", "_max"):
            if key.endswith(suffix) or f"{suffix}_" in key:
                name_ = key.split(suffix)[0]
                lo, hi = limits.get(name_, (None, None))
                val = _num(f"{p}: [card]", card, key, positive=False)
                limits[name_] = (val, hi) if suffix == "_min" else (lo, val)
                break
        else:
            raise SpecError(f"{p}: [card] {key}: expected NAME_min or NAME_max (SI), e.g. "
                            "k_s_min = 5e6")
    for name_, (lo, hi) in limits.items():
        if lo is not None and hi is not None and lo > hi:
            raise SpecError(f"{p}: [card] {name_}_min = {lo:g} > {name_}_max = {hi:g}: no "
                            "value can pass")
    temp = _table(p, doc, "temperature", _TEMP_KEYS)
    t_c = _num(f"{p}: [temperature]", temp, "nominal_c", False, positive=False, above=-273.15)
    return Spec(name, tuple(pts), tuple(stiff), limits,
                None if t_c is None else t_c + 273.15,
                _num(f"{p}: [temperature]", temp, "band_k", False, 5.0), str(p))


# ---------------------------------------------------------------------------------------------
def _band(nominal: float, pt: Point) -> tuple[float, float]:
    tol = max(abs(nominal) * pt.tolerance_pct / 100.0, pt.floor)
    return nominal - tol, nominal + tol


def _match(rows, velocity, stroke):
    best = None
    for r in rows:
        dv = abs(r["velocity_mms"] * 1e-3 / velocity - 1)
        da = 0.0 if stroke is None else abs(r["amplitude_mm"] * 1e-3 / stroke - 1)
        if dv <= V_MATCH and da <= A_MATCH and (best is None or dv + da < best[0]):
            best = (dv + da, r)
    return None if best is None else best[1]


def simulated_characteristics(card, velocity: float, stroke: float) -> dict:
    """The card's characteristic values of a sine test (5 cycles, 200 points each; the last
    two read as the bench reads them)."""
    from dampfit.models.frequency import first_harmonic
    from dampfit.models.simulation import simulate

    model, values = card.build()
    f = velocity / (2 * math.pi * stroke)
    t = np.linspace(0, 5 / f, 1001)
    x = stroke * np.sin(2 * math.pi * f * t)
    F = simulate(model, values, t, x)
    keep = t >= 3 / f
    v = np.gradient(x, t)
    near = keep & (np.abs(x) < 0.1 * stroke)
    h = first_harmonic(t[keep], x[keep], F[keep], f)
    return {"peak_force_rebound_n": float(np.median(F[near & (v > 0)])),
            "peak_force_compression_n": float(np.median(F[near & (v < 0)])),
            "k_storage_n_per_m": h.k_storage, "k_loss_n_per_m": h.k_loss,
            "loss_angle_deg": float(np.degrees(h.loss_angle))}


def accept(camp: Campaign | None, spec: Spec, card=None) -> dict:
    """The acceptance document: every point per direction with its band, measured (or
    simulated) value, margin and pass; stiffness points; card limits; the verdict."""
    from dampfit.bench.ingest import summary_rows

    rows = summary_rows(camp) if camp is not None else []
    temps = {}
    if camp is not None:
        for t in camp.tests:
            if t.temperature is not None:
                temps[t.name] = float(np.mean(t.temperature))
    out_pts, notes = [], []
    rng = card.fitted_speed_range() if card is not None else None
    ext = set()  # speeds [mm/s] of the simulated points beyond that range

    def beyond(v: float) -> bool:
        """A speed outside the tests the card was identified from (5 % margin)."""
        return rng is not None and not (rng[0] / 1.05 <= v <= rng[1] * 1.05)

    for pt in spec.points:
        r = _match(rows, pt.velocity, pt.stroke)
        source = "measured"
        if r is None:
            if card is not None:
                vals = simulated_characteristics(card, pt.velocity,
                                                 pt.stroke or DEFAULT_STROKE_MM * 1e-3)
                source = "simulated"
            else:
                vals, source = {}, "untested"
        else:
            vals = r
        for direction, nominal, key, sign in (("rebound", pt.rebound, "peak_force_rebound_n", 1),
                                              ("compression", pt.compression,
                                               "peak_force_compression_n", -1)):
            if nominal is None:
                continue
            lo, hi = _band(nominal, pt)
            meas = vals.get(key)
            meas = None if meas is None else sign * meas
            ok = meas is not None and lo <= meas <= hi
            margin = None if meas is None else min(meas - lo, hi - meas)
            rec = {"velocity_mms": pt.velocity * 1e3,
                   "stroke_mm": None if pt.stroke is None else pt.stroke * 1e3,
                   "direction": direction, "nominal_kn": nominal / 1e3, "low_kn": lo / 1e3,
                   "high_kn": hi / 1e3, "measured_kn": None if meas is None else meas / 1e3,
                   "margin_kn": None if margin is None else margin / 1e3, "pass": bool(ok),
                   "source": source, "test": r["name"] if r else None}
            if source == "simulated" and beyond(pt.velocity):
                rec["extrapolated"] = True
                ext.add(pt.velocity * 1e3)
            if r is not None and spec.temperature is not None and r["name"] in temps:
                dT = temps[r["name"]] - spec.temperature
                rec["temperature_c"] = temps[r["name"]] - 273.15
                if abs(dT) > spec.temperature_band:
                    rec["pass"] = False
                    rec["reason"] = (f"tested at {temps[r['name']] - 273.15:.1f} degC, outside "
                                     f"{spec.temperature - 273.15:.1f} +- {spec.temperature_band:g} K")
            out_pts.append(rec)
    stiff = []
    for sp in spec.stiffness:
        r = None
        for row in rows:
            if abs(row["frequency_hz"] / sp.frequency - 1) <= F_MATCH and \
                    abs(row["amplitude_mm"] * 1e-3 / sp.amplitude - 1) <= A_MATCH and \
                    row.get("k_storage_n_per_m") is not None:
                r = row
                break
        source = "measured"
        if r is None and card is not None:
            r = simulated_characteristics(card, 2 * math.pi * sp.frequency * sp.amplitude,
                                          sp.amplitude)
            source = "simulated"
        elif r is None:
            source = "untested"
        checks = []
        if r is not None:
            ks, kl = r["k_storage_n_per_m"], r["k_loss_n_per_m"]
            la = r["loss_angle_deg"]
            for what, nom, got, tol in (
                    ("kstar_kn_per_mm", sp.kstar, math.hypot(ks, kl), sp.kstar_tol_pct),
                    ("k_storage_kn_per_mm", sp.k_storage, ks, sp.kstar_tol_pct),
                    ("k_loss_kn_per_mm", sp.k_loss, kl, sp.kstar_tol_pct)):
                if nom is not None:
                    lo, hi = nom * (1 - tol / 100), nom * (1 + tol / 100)
                    checks.append({"quantity": what, "nominal": nom / 1e6, "low": lo / 1e6,
                                   "high": hi / 1e6, "measured": got / 1e6,
                                   "pass": bool(lo <= got <= hi)})
            if sp.loss_angle is not None:
                lo, hi = sp.loss_angle - sp.loss_angle_tol, sp.loss_angle + sp.loss_angle_tol
                checks.append({"quantity": "loss_angle_deg", "nominal": sp.loss_angle,
                               "low": lo, "high": hi, "measured": la,
                               "pass": bool(lo <= la <= hi)})
        stiff.append({"frequency_hz": sp.frequency, "amplitude_mm": sp.amplitude * 1e3,
                      "source": source, "test": r.get("name") if r and source == "measured"
                      else None, "checks": checks,
                      "pass": bool(checks) and all(c["pass"] for c in checks)})
        v_sp = 2 * math.pi * sp.frequency * sp.amplitude
        if source == "simulated" and beyond(v_sp):
            stiff[-1]["extrapolated"] = True
            ext.add(v_sp * 1e3)
    limits = []
    if spec.card_limits:
        if card is None:
            notes.append("the specification limits the fitted card's parameters; no card was "
                         "given (--card): not checked")
        else:
            for name, (lo, hi) in spec.card_limits.items():
                rec = card.params.get(name)
                val = None if rec is None else float(rec["value"])
                ok = val is not None and (lo is None or val >= lo) and (hi is None or val <= hi)
                limits.append({"param": name, "min": lo, "max": hi, "value": val,
                               "pass": bool(ok)})
    sim = sorted({p["velocity_mms"] for p in out_pts if p["source"] == "simulated"})
    if sim:
        notes.append(f"{', '.join(f'{v:g}' for v in sim)} mm/s: no test at "
                     f"{'this point' if len(sim) == 1 else 'these points'}; the card's "
                     "simulation gives them (marked simulated)")
    if ext:
        notes.append(f"{', '.join(f'{v:.4g}' for v in sorted(ext))} mm/s: outside the tests the card "
                     f"was identified from ({rng[0] * 1e3:.4g} to {rng[1] * 1e3:.4g} mm/s): "
                     "extrapolated from its law (marked extrapolated)")
    if card is not None:
        for w in (card.provenance.get("fit") or {}).get("warnings") or []:
            if "not identified" in w:
                notes.append(f"the card's fit: {w}")
    allp = [p["pass"] for p in out_pts] + [s["pass"] for s in stiff] + [c["pass"] for c in limits]
    return {"spec": spec.name, "verdict": "pass" if allp and all(allp) else "fail",
            "points": out_pts, "stiffness": stiff, "card_limits": limits, "notes": notes,
            "failed": sum(1 for p in allp if not p)}


def plan_for(spec: Spec, cycles: int = 5):
    """The test programme a specification needs: one sine per characteristic point (its stroke,
    or 25 mm) and per stiffness point (its amplitude and frequency)."""
    try:
        return _plan_for(spec, cycles)
    except PlanError as exc:  # a test the bench cannot run (its rate, its frequency...)
        if isinstance(exc, SpecError):
            raise
        raise SpecError(f"{spec.source or spec.name}: the tests it needs: {exc}") from None


def _plan_for(spec: Spec, cycles: int):
    from dampfit.bench.plan import Cycle, Plan, TestSpec

    tests, seen = [], set()
    for pt in spec.points:
        A = pt.stroke or DEFAULT_STROKE_MM * 1e-3
        key = (round(A, 6), round(pt.velocity, 6))
        if key in seen:
            continue
        seen.add(key)
        tests.append(TestSpec(name=f"v{pt.velocity * 1e3:g}mms-A{A * 1e3:g}mm",
                              cycle=Cycle.of(amplitude=A, velocity=pt.velocity),
                              group="characteristic", cycles=cycles,
                              exposes=("asymmetry", "blow_off")))
    for sp in spec.stiffness:
        tests.append(TestSpec(name=f"K-{sp.frequency:g}Hz-A{sp.amplitude * 1e3:g}mm",
                              cycle=Cycle.of(amplitude=sp.amplitude, frequency=sp.frequency),
                              group="dynamic stiffness", cycles=cycles,
                              exposes=("series_stiffness",)))
    return Plan(f"spec:{spec.name}", tuple(tests), description=f"the tests {spec.name} needs",
                source=spec.source)


def report_text(doc: dict) -> str:
    """The table ``dampfit accept`` prints."""
    L = [f"specification {doc['spec']}: {doc['verdict'].upper()}"
         + (f" ({doc['failed']} check(s) failed)" if doc["failed"] else "")]
    L.append(f"{'v [mm/s]':>8} {'A [mm]':>6} {'direction':<11} {'nominal':>8} {'low':>7} "
             f"{'high':>7} {'value':>7} {'margin':>7}  [kN]  result   source")
    for p in doc["points"]:
        def f(v):
            return "-" if v is None else f"{v:.3f}"
        stroke = "-" if p["stroke_mm"] is None else f"{p['stroke_mm']:.4g}"
        L.append(f"{p['velocity_mms']:8.4g} {stroke:>6} "
                 f"{p['direction']:<11} {p['nominal_kn']:8.3f} {p['low_kn']:7.3f} "
                 f"{p['high_kn']:7.3f} {f(p['measured_kn']):>7} {f(p['margin_kn']):>7}        "
                 f"{'pass' if p['pass'] else 'FAIL':<8} {p['source']}"
                 + (", extrapolated" if p.get("extrapolated") else "")
                 + (f"  ({p['reason']})" if p.get("reason") else ""))
    for s in doc["stiffness"]:
        for c in s["checks"] or [{"quantity": "-", "pass": False}]:
            L.append(f"stiffness {s['frequency_hz']:g} Hz, {s['amplitude_mm']:g} mm: "
                     f"{c['quantity']}" + (f" {c['measured']:.4g} in [{c['low']:.4g}, "
                                           f"{c['high']:.4g}]" if "measured" in c else "")
                     + f"  {'pass' if c['pass'] else 'FAIL'}  {s['source']}"
                     + (", extrapolated" if s.get("extrapolated") else ""))
    for c in doc["card_limits"]:
        value = "(not a parameter of the card)" if c["value"] is None else f"{c['value']:.4g}"
        lo = "-inf" if c["min"] is None else f"{c['min']:g}"
        hi = "inf" if c["max"] is None else f"{c['max']:g}"
        L.append(f"card {c['param']} = {value} in [{lo}, {hi}]: "
                 f"{'pass' if c['pass'] else 'FAIL'}")
    L += [f"note: {n}" for n in doc["notes"]]
    return "\n".join(L)


def write_report(doc: dict, camp: Campaign | None, folder, force: bool = False) -> Path:
    """The F-v plot with the tolerance band of every point and the measured characteristic,
    and the table, as an HTML page."""
    from dampfit.common import html as H
    from dampfit.common.figures import png, pyplot

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 5))
    for p in doc["points"]:
        sgn = 1 if p["direction"] == "rebound" else -1
        v = sgn * p["velocity_mms"]
        ax.plot([v, v], [sgn * p["low_kn"], sgn * p["high_kn"]], color="tab:green", lw=6,
                alpha=0.4, solid_capstyle="butt")
        if p["measured_kn"] is not None:
            ax.plot(v, sgn * p["measured_kn"], "o" if p["source"] == "measured" else "s",
                    color="tab:blue" if p["pass"] else "tab:red", mfc="none"
                    if p["source"] == "simulated" else None)
    ax.axhline(0, color="k", lw=0.6)
    ax.axvline(0, color="k", lw=0.6)
    ax.set(xlabel="peak velocity [mm/s] (compression negative)", ylabel="force [kN]",
           title=f"{doc['spec']}: {doc['verdict']} (band: tolerance; o measured, "
                 "square simulated; red: fail)")
    fig.tight_layout()
    img = png(fig)
    return H.write_report(folder, f"{doc['spec']}: {doc['verdict']}",
                          [("Verdict", H.preformatted(report_text(doc)))],
                          {"fv_band.png": img}, force=force, figures_heading="F-v against the band")
