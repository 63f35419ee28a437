"""The verdict of one damper against a specification (:mod:`dampfit.acceptance.spec`), its
table and its report page.

Measured values are the conditioned tests' characteristic values as ``dampfit ingest`` prints
them (the median force where the piston passes mid-stroke, per direction: EN 13802's reading at
peak velocity; first-harmonic K', K'' and loss angle).  A point no test matches may be taken
from a damper card's simulation — always marked ``"source": "simulated"``; without a card it
is ``"untested"`` and fails.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dampfit.acceptance.spec import DEFAULT_STROKE_MM, Point, Spec
from dampfit.bench.campaign import Campaign

V_MATCH = 0.05        # a test matches a point within 5 % in peak velocity ...
A_MATCH = 0.10        # ... and 10 % in stroke (when the point gives one)
F_MATCH = 0.05        # stiffness points: 5 % in frequency, 10 % in amplitude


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
    """The characteristic values a damper card predicts for a sine test.

    The card's model is simulated over 5 cycles of ``x = stroke sin(2 pi f t)``,
    ``f = velocity / (2 pi stroke)`` (200 points a cycle); the last two cycles are read as the
    bench reads them: the median force where ``|x| < 0.1 stroke`` per direction, and the first
    harmonic.

    Parameters
    ----------
    card : dampfit.models.card.Card
        The damper card.
    velocity : float
        Peak velocity [m/s].
    stroke : float
        Amplitude [m].

    Returns
    -------
    dict
        ``peak_force_rebound_n``, ``peak_force_compression_n`` [N] (compression negative),
        ``k_storage_n_per_m``, ``k_loss_n_per_m`` [N/m] and ``loss_angle_deg`` [deg].
    """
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


def _stiffness_points(spec: Spec, rows: list, card, beyond, ext: set) -> list[dict]:
    """The specification's stiffness points: each matched to a test within F_MATCH in
    frequency and A_MATCH in amplitude, else simulated from the card (``extrapolated`` and
    its speed added to ``ext`` beyond the card's speeds), else untested; their checks."""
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
    return stiff


@dataclass
class Acceptance:
    """One damper's verdict against a specification (:func:`accept`).

    Attributes
    ----------
    spec : str
        The specification's name.
    verdict : str
        ``"pass"`` or ``"fail"``.
    points : list of dict
        Per characteristic point and direction: ``velocity_mms``, ``stroke_mm``,
        ``direction``, ``nominal_kn``, ``low_kn``, ``high_kn``, ``measured_kn``, ``margin_kn``
        [kN], ``pass``, ``source`` (measured, simulated, untested), ``test``; where they apply
        ``extrapolated``, ``temperature_c``, ``reason``.
    stiffness : list of dict
        Per stiffness point: frequency [Hz], amplitude [mm], its checks, the source.
    card_limits : list of dict
        Per limited card parameter: ``param``, ``min``, ``max``, ``value``, ``pass``.
    notes : list of str
        What the verdict rests on, in words.
    failed : int
        The number of failed checks.
    warnings : list of str or None
        The campaign's reading warnings (set by the command; None: not given).
    """

    spec: str
    verdict: str
    points: list
    stiffness: list
    card_limits: list
    notes: list
    failed: int
    warnings: list | None = None

    def to_dict(self) -> dict:
        """The JSON document (``warnings`` only when set).

        Returns
        -------
        dict
        """
        d = dict(self.__dict__)
        if d["warnings"] is None:
            del d["warnings"]
        return d

    def report(self) -> str:
        """The verdict table ``dampfit accept`` prints (:func:`report_text`).

        Returns
        -------
        str
        """
        return report_text(self)


def accept(camp: Campaign | None, spec: Spec, card=None) -> Acceptance:
    """The verdict of one damper against a specification.

    Each characteristic point is matched to the test closest to it within 5 % in peak velocity
    and 10 % in stroke (``V_MATCH``, ``A_MATCH``), each stiffness point within 5 % in frequency
    and 10 % in amplitude; a point without a test is simulated from ``card``
    (``"source": "simulated"``, ``"extrapolated"`` outside the speeds the card was fitted
    from) or else ``"untested"`` and failed.  A matched test whose mean temperature is outside
    the specification's band fails.

    Parameters
    ----------
    camp : dampfit.bench.campaign.Campaign or None
        The damper's conditioned tests; ``None``: no measurement (everything from the card).
    spec : Spec
        The specification.
    card : dampfit.models.card.Card, optional
        The fitted card, for the points no test matches and the ``[card]`` limits.

    Returns
    -------
    Acceptance
        The verdict, each point and stiffness check with its band and value, the card's
        limits, the notes and the number of failed checks.
    """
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
    stiff = _stiffness_points(spec, rows, card, beyond, ext)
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
        fit = card.provenance.get("fit") or {}
        # the kinds say which of the fit's warnings matter here (a card of an older version
        # has none: its warnings are not read as prose)
        for w, k in zip(fit.get("warnings") or [], fit.get("warning_kinds") or []):
            if k in ("fit.not_identified", "fit.singular", "fit.on_bound", "fit.single_frequency"):
                notes.append(f"the card's fit: {w}")
    allp = [p["pass"] for p in out_pts] + [s["pass"] for s in stiff] + [c["pass"] for c in limits]
    return Acceptance(spec=spec.name, verdict="pass" if allp and all(allp) else "fail",
                      points=out_pts, stiffness=stiff, card_limits=limits, notes=notes,
                      failed=sum(1 for p in allp if not p))


def report_text(doc: dict) -> str:
    """The verdict table that ``dampfit accept`` prints.

    Parameters
    ----------
    doc : Acceptance or dict
        The verdict of :func:`accept` (or its JSON document).

    Returns
    -------
    str
        The verdict line, one line per point and direction [kN], per stiffness check and per
        card limit, then the notes.
    """
    if isinstance(doc, Acceptance):
        doc = doc.to_dict()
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


def write_report(doc: Acceptance | dict, camp: Campaign | None, folder,
                 force: bool = False) -> Path:
    """Write the verdict's HTML report: the table and the F-v plot against the bands.

    The plot shows each point's band and its measured (circle) or simulated (square) value,
    red when it fails.

    Parameters
    ----------
    doc : Acceptance or dict
        The verdict of :func:`accept` (or its JSON document).
    camp : dampfit.bench.campaign.Campaign or None
        The tests (not drawn: the plot uses the values in ``doc``).
    folder : str or pathlib.Path
        The report folder (``report.html`` and ``fv_band.png``).
    force : bool
        Overwrite an existing report.

    Returns
    -------
    pathlib.Path
        The path of ``report.html``.

    Raises
    ------
    OutputExistsError
        The report exists and ``force`` is false.
    """
    if isinstance(doc, Acceptance):
        doc = doc.to_dict()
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
