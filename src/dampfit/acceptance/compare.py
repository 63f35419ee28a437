r"""Before and after: two characterisations of the same damper compared (``dampfit compare``).

Each side is a campaign (a folder or files, ingested and fitted with the model given) or a
damper card.  Compared, each change with the combined uncertainty of the two sides:

* **the characteristic** F(v) at the rated velocities, both directions: the quasi-static law
  of each side's fitted model (valves closed, reference temperature), at the velocities of a
  specification's points when one is given, else at the tool's EN 13802-style ladder (10, 30,
  60, 100, 150, 200, 300 mm/s) within the speeds both sides were tested at;
* **the series stiffness** (``k_s``, or ``k_t`` where the model has a stiffness per direction) and **the dry
  friction** (``f_c``) when the model has them;
* **the measured force** at mid-stroke of every test both campaigns share (same amplitude
  and frequency within 5 %; no model) and **the dissipated energy per cycle** of those
  tests, measured from the loops themselves, cycle by cycle.

**Uncertainty.**  A fitted quantity q(p) takes the fit's covariance through its gradient (the
delta method): u(q)^2 = g^T C g, g the central-difference gradient of q in the parameters, C
from the standard errors and the correlations the fit reports (the card's ``stderr`` and
``correlation``); the standard errors are those of :mod:`dampfit.fitting.identify`, inflated
for the residual's autocorrelation.  A measured energy per cycle takes the scatter of its
cycles, u = s / sqrt(n).  A change d = (after - before) / before has the combined relative
uncertainty u_d = sqrt(u_b^2 + u_a^2) / |before| (the two sides independent).  A change is
**significant** when |d| > 2 u_d.  With a tolerance T (``--tolerance`` or the specification's
allowed change) a change is **exceeded** when |d| - 2 u_d > T (beyond the tolerance even at
the edge of its uncertainty), **within** when |d| + 2 u_d <= T, else **undecided** (the two
characterisations do not tell).

**Temperature.**  Where the tests logged one, each side's mean over its evaluated cycles is
reported; where both campaigns logged one, both are referred to one reference temperature
through the law's thermal fade (:func:`read_sides`: each fitted with ``thermal_fade`` at that
``t_ref``, its fade fitted from its own tests or stated; the measured forces and energies
referred through the side's fitted model).  Otherwise (cards, a side without temperatures,
``correct=False``) no correction is made and the temperatures are said beside the changes.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dampfit.common.errors import InputError

LADDER_MMS = (10.0, 30.0, 60.0, 100.0, 150.0, 200.0, 300.0)   # the en13802-routine preset's
MATCH = 0.05        # tests match when amplitude and frequency agree within 5 %
FADE_RANGE_K = 3.0  # a campaign's tests must span this much temperature to fit its own fade
AUTO_REFERENCE_K = 2.0  # sides whose mean temperatures differ by more are corrected by default
SIGNIFICANT = 2.0   # a change beyond this many combined standard uncertainties


class CompareError(InputError):
    """Two characterisations that cannot be compared (the message says why)."""


@dataclass
class Side:
    """One characterisation: its card (fitted here from a campaign, or read) and its tests.

    Attributes
    ----------
    label : str
        What the user gave.
    card : Card
        The damper card (values, standard errors, correlations).
    campaign : Campaign or None
        The tests, for a campaign (None for a card).
    temperature_c : float or None
        Mean temperature over the evaluated cycles [degC], where logged.
    reference_c : float or None
        The reference temperature [degC] the side is corrected to (None: not corrected).
    kappa : float or None
        The thermal fade [1/K] the correction used (fitted or stated).
    correction : str or None
        How the side was corrected, or why not, in words.
    """

    label: str
    card: object
    campaign: object = None
    temperature_c: float | None = None
    reference_c: float | None = None
    kappa: float | None = None
    correction: str | None = None

    def referral(self, test) -> tuple[float, float]:
        """What a measured quantity of ``test`` is multiplied by to refer it to the reference
        temperature: (energy per cycle, half force range), each the ratio of the side's own
        fitted model run on the test's stroke at the reference temperature to the same run at
        the test's logged temperature (1, 1 when the side is not corrected).  Through the
        model, not the fade factor alone: above the Maxwell corner a weaker law dissipates
        more, not less.

        Parameters
        ----------
        test : Test
            One of the side's tests.

        Returns
        -------
        (float, float)
        """
        if self.kappa is None or self.reference_c is None or test.temperature is None:
            return 1.0, 1.0
        from dataclasses import replace

        from dampfit import models
        from dampfit.bench.characteristics import characteristics

        model, values = self.card.build()
        t0, t1 = test.evaluated if test.evaluated else (test.t[0], test.t[-1])
        sel = (test.t >= t0) & (test.t <= t1)
        out = []
        for temp in (np.full(len(test.t), self.reference_c + 273.15),
                     np.asarray(test.temperature, float)):
            f = models.simulate(model, values, test.t, test.x, temperature=temp)
            e = loop_energy(test.t[sel], test.x[sel], f[sel], test.nominal.frequency)
            # the half range at mid-stroke, read as ingest reads the measured one
            c = characteristics(replace(test, force=f, quality=[], meta={}))
            fr, fc = c.get("peak_force_rebound_n"), c.get("peak_force_compression_n")
            out.append((e, 0.5 * (fr - fc) if fr is not None and fc is not None else 0.0))
        (e_ref, h_ref), (e_t, h_t) = out
        return (e_ref / e_t if e_t else 1.0), (h_ref / h_t if h_t else 1.0)

    def speed_range(self) -> tuple[float, float] | None:
        """(slowest, fastest) peak speed of its tests [m/s], or the card's fitted range."""
        if self.campaign is not None:
            v = [t.nominal.velocity for t in self.campaign.tests if t.nominal is not None]
            return (min(v), max(v)) if v else None
        return self.card.fitted_speed_range()


def _temperatures(camp) -> tuple[float, float, float] | None:
    """Mean, lowest and highest temperature over the evaluated cycles [degC], or None."""
    vals = []
    for t in camp.tests:
        if t.temperature is not None:
            t0, t1 = t.evaluated if t.evaluated else (t.t[0], t.t[-1])
            sel = (t.t >= t0) & (t.t <= t1)
            vals.append(np.asarray(t.temperature)[sel] - 273.15)
    if not vals:
        return None
    means = [float(np.mean(v)) for v in vals]
    return (float(np.mean(means)), float(min(np.min(v) for v in vals)),
            float(max(np.max(v) for v in vals)))


def _load(path, ingest_options):
    """A card read, or a campaign ingested: (card or None, campaign or None)."""
    p = Path(path)
    if not p.exists():
        raise CompareError(f"{p}: no such file or folder")
    if p.is_file() and p.suffix.lower() == ".json":
        from dampfit.models.card import load_card

        return load_card(p), None
    from dampfit.bench.ingest import ingest

    return None, ingest([p], ingest_options)


def _fit_side(label, path, camp, model: str, reference_c, fade) -> Side:
    """A campaign fitted, corrected to ``reference_c`` [degC] through the thermal fade law when
    it is given (module docstring)."""
    from dampfit import models
    from dampfit.fitting.identify import identify

    temps = _temperatures(camp)
    mean_c = temps[0] if temps else None
    if reference_c is None:
        res = identify(camp, model, progress=False)
        return Side(label, res.card([path]), camp, mean_c)
    if temps is None:
        res = identify(camp, model, progress=False)
        return Side(label, res.card([path]), camp, None,
                    correction="not corrected: its tests logged no temperature")
    m = models.get_model(model)
    if not m.has("thermal_fade"):
        m = m.extend("thermal_fade")
    fixed = {"t_ref": reference_c + 273.15}
    span = temps[2] - temps[1]
    if fade is not None:
        fixed["kappa"] = fade
        how = f"the stated fade {100 * fade:.3g} %/K"
    elif span >= FADE_RANGE_K:
        how = f"its fade fitted from the {span:.1f} K its tests span"
    else:
        res = identify(camp, model, progress=False)
        return Side(label, res.card([path]), camp, mean_c, correction=(
            f"not corrected: its tests span {span:.1f} K, too little to measure the fade "
            f"(at least {FADE_RANGE_K:g} K); state one with --fade"))
    res = identify(camp, m, progress=False, fixed=fixed)
    kappa = float(res.values["kappa"])
    se = res.stderr.get("kappa")
    how += (f": kappa {100 * kappa:.3g}" + (f" +- {100 * se:.2g}" if se else "") + " %/K"
            if fade is None else "")
    return Side(label, res.card([path]), camp, mean_c, reference_c, kappa,
                f"corrected from {mean_c:.1f} to {reference_c:.1f} degC through the law's "
                f"thermal fade 1 - kappa (T - T_ref), {how}")


def read_side(path, model: str = "maxwell", ingest_options=None, label: str | None = None,
              reference_c: float | None = None, fade: float | None = None) -> Side:
    """A side of the comparison: a card (``.json``) read, or a campaign ingested and fitted.

    Parameters
    ----------
    path : str or pathlib.Path
        A card, a campaign folder or a file.
    model : str
        The model a campaign is fitted with.
    ingest_options : IngestOptions, optional
        How a campaign is read.
    label : str, optional
        Its name in the results (default the path).
    reference_c : float, optional
        Correct the campaign to this temperature [degC] (:func:`read_sides`).
    fade : float, optional
        A stated thermal fade [1/K] for the correction (default fitted from the tests).

    Returns
    -------
    Side

    Raises
    ------
    CompareError
        A path that does not exist.
    """
    card, camp = _load(path, ingest_options)
    label = label or str(path)
    if card is not None:
        return Side(label, card)
    return _fit_side(label, Path(path), camp, model, reference_c, fade)


def read_sides(before, after, model: str = "maxwell", ingest_options=None,
               reference_c: float | None = None, fade: float | None = None,
               correct: bool = True) -> tuple[Side, Side]:
    """Both sides of a comparison, corrected to one reference temperature where their tests
    logged one.

    The reference is ``reference_c``, or by default, when both campaigns logged temperatures
    whose means differ by more than ``AUTO_REFERENCE_K``, the mean of the two.  Each campaign
    is then fitted with its model and the thermal fade ``1 - kappa (T - T_ref)`` at that
    ``T_ref``: its law (the characteristic, the stiffness) is the damper's at the reference.
    kappa is fitted from the campaign's own tests when they span ``FADE_RANGE_K`` or more
    (each sample at its logged temperature), else taken from ``fade`` when stated, else the
    side is not corrected (said).  The measured forces and the energies per cycle of each test
    are referred through the side's fitted model (:meth:`Side.referral`: its run on the test's
    stroke at the reference temperature over its run at the test's).  A card is not corrected
    (a card with ``thermal_fade`` refers to its own ``t_ref``).

    Parameters
    ----------
    before, after : str or pathlib.Path
        The two characterisations (cards or campaigns).
    model : str
        The model a campaign is fitted with.
    ingest_options : IngestOptions, optional
        How a campaign is read.
    reference_c : float, optional
        The reference temperature [degC].
    fade : float, optional
        A stated thermal fade [1/K].
    correct : bool
        False: no correction at all (the temperatures are still said).

    Returns
    -------
    (Side, Side)
    """
    loaded = [_load(p, ingest_options) for p in (before, after)]
    if correct and reference_c is None:
        temps = [_temperatures(camp) if camp is not None else None for _, camp in loaded]
        if all(t is not None for t in temps) and abs(temps[0][0] - temps[1][0]) > AUTO_REFERENCE_K:
            reference_c = round(0.5 * (temps[0][0] + temps[1][0]), 1)
    out = []
    for path, (card, camp) in zip((before, after), loaded):
        if card is not None:
            side = Side(str(path), card)
            if correct and reference_c is not None:
                side.correction = "not corrected: a card (its law refers to its own t_ref)"
            out.append(side)
        else:
            out.append(_fit_side(str(path), Path(path), camp, model,
                                 reference_c if correct else None, fade))
    return out[0], out[1]


def _covariance(card, names: list[str]) -> np.ndarray | None:
    """The parameters' covariance from the card's standard errors and correlations; None when
    a varied parameter has no standard error."""
    sd = []
    for n in names:
        s = card.params[n].get("stderr")
        if s is None or not math.isfinite(s):
            return None
        sd.append(float(s))
    sd = np.array(sd)
    R = np.eye(len(names))
    for key, rho in (card.correlation or {}).items():
        a, b = key.split(",")
        if a in names and b in names:
            i, j = names.index(a), names.index(b)
            R[i, j] = R[j, i] = float(rho)
    return R * np.outer(sd, sd)


def _with_uncertainty(card, quantity) -> tuple[float, float | None]:
    """``(q, u(q))`` of a function of the card's values by the delta method (module
    docstring); u is None without standard errors."""
    model, values = card.build()
    q0 = float(quantity(model, values))
    names = [n for n, r in card.params.items() if r.get("vary", True) and n in values]
    C = _covariance(card, names)
    if C is None:
        return q0, None
    g = np.zeros(len(names))
    for i, n in enumerate(names):
        # central differences, one-sided at a bound (a value fitted onto its bound)
        h = 1e-4 * max(abs(values[n]), 1e-12)
        lo_b, hi_b = card.params[n].get("min"), card.params[n].get("max")
        up, dn = dict(values), dict(values)
        up[n] = values[n] + h if hi_b is None else min(values[n] + h, hi_b)
        dn[n] = values[n] - h if lo_b is None else max(values[n] - h, lo_b)
        if up[n] == dn[n]:
            continue
        g[i] = (quantity(model, up) - quantity(model, dn)) / (up[n] - dn[n])
    return q0, float(math.sqrt(max(g @ C @ g, 0.0)))


def _force_at(v: float):
    def q(model, values):
        from dampfit.models.simulation import quasi_static_force

        return float(quasi_static_force(model.compile(values), np.array([v]))[0])
    return q


def _param(name: str):
    def q(model, values):
        return float(values[name])
    return q


def _stiffness(values: dict) -> str | None:
    return "k_s" if "k_s" in values else ("k_t" if "k_t" in values else None)


@dataclass
class Change:
    """One quantity before and after.

    Attributes
    ----------
    quantity : str
        What is compared (``force at 100 mm/s, rebound``, ``series stiffness``, ...).
    where : str
        The test or velocity it is at.
    unit : str
        The unit of ``before`` and ``after``.
    before, after : float
        The values.
    u_before, u_after : float or None
        Their standard uncertainties.
    change_pct : float
        (after - before) / before [%].
    uncertainty_pct : float or None
        The change's combined standard uncertainty [%].
    verdict : str
        ``significant``, ``within noise``; with a tolerance ``exceeded``, ``within`` or
        ``undecided``; ``not resolved`` when the value before is within twice its uncertainty
        of zero (no relative change can be told).
    extrapolated : bool
        A velocity outside the speeds one side was tested at.
    """

    quantity: str
    where: str
    unit: str
    before: float
    after: float
    u_before: float | None
    u_after: float | None
    change_pct: float
    uncertainty_pct: float | None
    verdict: str = ""
    extrapolated: bool = False
    velocity: float | None = None
    direction: str | None = None

    def label(self) -> str:
        """The quantity and where, in words."""
        return self.quantity if self.where in self.quantity else f"{self.quantity} ({self.where})"

    def to_dict(self) -> dict:
        """The change as JSON.

        Returns
        -------
        dict
        """
        return dict(self.__dict__)

    def row(self) -> dict:
        """A characteristic point as the JSON's ``rows`` give it.

        Returns
        -------
        dict
            ``velocity_m_per_s``, ``direction``, ``before_n``, ``after_n``, ``change_pct``,
            ``uncertainty_pct``, ``verdict``, ``extrapolated``.
        """
        return {"velocity_m_per_s": self.velocity, "direction": self.direction,
                "before_n": self.before, "after_n": self.after, "change_pct": self.change_pct,
                "uncertainty_pct": self.uncertainty_pct, "verdict": self.verdict,
                "extrapolated": self.extrapolated}


def _change(quantity, where, unit, b, ub, a, ua, tol) -> Change:
    if ub is not None and abs(b) <= SIGNIFICANT * ub:
        # a value within its uncertainty of zero (a friction the fit did not need): a change
        # relative to it means nothing
        d = (a - b) / b if b else float("nan")
        return Change(quantity, where, unit, b, a, ub, ua, 100 * d, None,
                      "not resolved (before within its uncertainty of zero)")
    d = (a - b) / b if b else float("nan")
    u = (math.sqrt((ub or 0.0) ** 2 + (ua or 0.0) ** 2) / abs(b)
         if b and ub is not None and ua is not None else None)
    if tol is None:
        verdict = ("significant" if u is not None and abs(d) > SIGNIFICANT * u else
                   "within noise" if u is not None else "no uncertainty")
    elif u is None:
        verdict = "exceeded" if abs(d) > tol else "within"
    else:
        verdict = ("exceeded" if abs(d) - SIGNIFICANT * u > tol else
                   "within" if abs(d) + SIGNIFICANT * u <= tol else "undecided")
    return Change(quantity, where, unit, b, a, ub, ua, 100 * d,
                  None if u is None else 100 * u, verdict)


def loop_energy(t, x, f, frequency: float) -> float:
    """The mean energy per cycle [J] of a loop record over its whole cycles.

    Parameters
    ----------
    t, x, f : ndarray
        Time [s], displacement [m], force [N].
    frequency : float
        The cycle frequency [Hz].

    Returns
    -------
    float
    """
    from dampfit.models.signals import loop_work

    n = int(math.floor((t[-1] - t[0]) * frequency + 1e-6))
    if n < 1:
        return float(loop_work(x, f))
    sel = t <= t[0] + n / frequency
    return float(loop_work(x[sel], f[sel])) / n


def _cycle_energies(test) -> np.ndarray:
    """The energy dissipated in each evaluated cycle [J] (the loop's area, cycle by cycle)."""
    from dampfit.models.signals import loop_work

    f0 = test.nominal.frequency
    t0, t1 = test.evaluated if test.evaluated else (test.t[0], test.t[-1])
    n = int(math.floor((t1 - t0) * f0 + 1e-6))
    out = []
    for k in range(n):
        sel = (test.t >= t0 + k / f0) & (test.t <= t0 + (k + 1) / f0)
        if sel.sum() > 10:
            out.append(loop_work(test.x[sel], test.force[sel]))
    return np.array(out)


def _shared_tests(before, after) -> list[tuple]:
    pairs = []
    for tb in before.tests:
        for ta in after.tests:
            nb, na = tb.nominal, ta.nominal
            if (nb and na and abs(na.amplitude / nb.amplitude - 1) <= MATCH
                    and abs(na.frequency / nb.frequency - 1) <= MATCH):
                pairs.append((tb, ta))
                break
    return pairs


def _measured_forces(cmp, pairs, before, after, tol) -> None:
    """The measured force at mid-stroke of each shared test (no model: what the bench read, as
    ``dampfit ingest`` tabulates it), split into its two parts: half the range between rebound
    and compression, the damping's, judged against the tolerance; and their mean, a static
    force (the gas force or the load-cell zero, which one test cannot tell from an asymmetry
    of the damper), reported and not judged."""
    from dampfit.bench.ingest import summary_rows

    rb = {r["name"]: r for r in summary_rows(before.campaign)}
    ra = {r["name"]: r for r in summary_rows(after.campaign)}
    moved = []
    for tb, ta in pairs:
        got = []
        for r, side, t in ((rb[tb.name], before, tb), (ra[ta.name], after, ta)):
            fr, fc = r.get("peak_force_rebound_n"), r.get("peak_force_compression_n")
            if fr is None or fc is None or not (math.isfinite(fr) and math.isfinite(fc)):
                break
            # the damping's half range referred to the reference temperature (the static
            # mean is no damping: not scaled)
            got.append((0.5 * (fr - fc) * side.referral(t)[1], 0.5 * (fr + fc)))
        if len(got) < 2:
            continue
        (hb, sb), (ha, sa) = got
        where = f"{tb.name}: {tb.nominal.velocity * 1e3:.4g} mm/s"
        cmp.changes.append(_change("measured force (half the rebound-compression range)",
                                   where, "N", hb, None, ha, None, tol))
        cmp.changes.append(Change("measured static force (mean of rebound and compression)",
                                  where, "N", sb, sa, None, None,
                                  100 * (sa - sb) / hb if hb else float("nan"), None,
                                  "not judged (gas force or load-cell zero)"))
        if hb and abs(sa - sb) > 0.02 * abs(hb):
            moved.append(f"{tb.name} ({sa - sb:+.4g} N)")
    if moved:
        cmp.notes.append("the measured loops moved as a whole in " + ", ".join(moved) + ": a "
                         "static force changed (the gas pressure, or the load-cell zero), not "
                         "the damping; its change is given in % of the half range and not "
                         "judged, and the fits take it as their load-cell offset")


@dataclass
class Comparison:
    """Two characterisations of one damper compared (module docstring).

    Attributes
    ----------
    before, after : Side
        The two sides.
    changes : list of Change
        The characteristic at the rated velocities, the stiffness, the friction, the energy
        per cycle of each shared test.
    tolerance_pct : float or None
        The change allowed [%].
    velocities_from : str
        Where the rated velocities come from.
    notes : list of str
        What was not compared and why, the temperatures.
    """

    before: Side
    after: Side
    changes: list = field(default_factory=list)
    tolerance_pct: float | None = None
    velocities_from: str = ""
    notes: list = field(default_factory=list)
    diagnosis: DiagnosedChanges | None = None

    @property
    def exceeded(self) -> list:
        """The changes beyond the tolerance."""
        return [c for c in self.changes if c.verdict == "exceeded"]

    def to_dict(self) -> dict:
        """The JSON of ``dampfit compare``.

        Returns
        -------
        dict
        """
        return {"before": self.before.label, "after": self.after.label,
                "model": {"before": self.before.card.model, "after": self.after.card.model},
                "temperature_c": {"before": self.before.temperature_c,
                                  "after": self.after.temperature_c},
                **({"temperature_correction": {
                    "reference_c": next((s.reference_c for s in (self.before, self.after)
                                         if s.reference_c is not None), None),
                    "kappa_per_k": {"before": self.before.kappa, "after": self.after.kappa},
                    "before": self.before.correction, "after": self.after.correction}}
                   if self.before.correction or self.after.correction else {}),
                "tolerance_pct": self.tolerance_pct, "velocities_from": self.velocities_from,
                "rows": [c.row() for c in self.changes if c.velocity is not None],
                "changes": [c.to_dict() for c in self.changes],
                "exceeded": [c.label() for c in self.exceeded],
                "undecided": [c.label() for c in self.changes if c.verdict == "undecided"],
                "notes": self.notes,
                **({"diagnosis": self.diagnosis.to_dict()} if self.diagnosis else {})}

    def report(self) -> str:
        """The table a person reads: each quantity before, after, the change and its
        uncertainty, the verdict.

        Returns
        -------
        str
        """
        out = [f"before: {self.before.label} ({self.before.card.model})",
               f"after:  {self.after.label} ({self.after.card.model})",
               f"rated velocities: {self.velocities_from}"
               + (f"; tolerance {self.tolerance_pct:g} %" if self.tolerance_pct is not None
                  else ""),
               f"{'quantity':<34} {'where':<26} {'before':>11} {'after':>11} {'change':>8} "
               f"{'+-2u':>7}  verdict"]
        for c in self.changes:
            u = "-" if c.uncertainty_pct is None else f"{SIGNIFICANT * c.uncertainty_pct:.2f}"
            out.append(f"{c.quantity[:34]:<34} {c.where[:26]:<26} {c.before:11.4g} "
                       f"{c.after:11.4g} {c.change_pct:+7.2f}% {u:>6}%  {c.verdict}"
                       + (" (extrapolated)" if c.extrapolated else ""))
        out += [f"note: {n}" for n in self.notes]
        if self.diagnosis is not None:
            out.append(self.diagnosis.report())
        if self.tolerance_pct is not None:
            out.append("exceeded: " + ("; ".join(c.label() for c in self.exceeded) or "none"))
        return "\n".join(out)


@dataclass
class DiagnosedChanges:
    """What changed in physical terms: the diagnosis of each side and the sizes of the effects
    of either, both sides fitted with the same model (:func:`diagnosed_changes`).

    Attributes
    ----------
    found_before, found_after : list of str
        The effects each side's diagnosis found (a card's: the catalogue effects its model
        has).
    model : str
        The model both sides were fitted with: the before side's final model with the
        effects found after added.
    effects : list of dict
        Per effect: ``effect``, ``found`` (``both``, ``before only``, ``after only``),
        ``changes`` (its parameters before and after: :class:`Change` dicts) and ``said`` (in
        words).
    notes : list of str
        What could not be compared, and why.
    """

    found_before: list
    found_after: list
    model: str
    effects: list = field(default_factory=list)
    notes: list = field(default_factory=list)

    def to_dict(self) -> dict:
        """The JSON's ``diagnosis``.

        Returns
        -------
        dict
        """
        return dict(self.__dict__)

    def report(self) -> str:
        """What changed, an effect a line.

        Returns
        -------
        str
        """
        out = [f"diagnosis: before {', '.join(self.found_before) or 'nothing found'}; after "
               f"{', '.join(self.found_after) or 'nothing found'}; both fitted as {self.model}"]
        out += [f"  {e['said']}" for e in self.effects]
        out += [f"  note: {n}" for n in self.notes]
        return "\n".join(out)


def _found(side: Side, budget: float | None):
    """A side's effects and final model: its campaign diagnosed, or its card's model read."""
    from dampfit.fitting.effects import EFFECTS

    if side.campaign is not None:
        from dampfit.fitting.diagnosis import diagnose

        d = diagnose(side.campaign, progress=False, time_budget=budget)
        return ([f.effect for f in d.findings], d.final_fit.model, d.final_fit.values,
                d.final_fit.stderr)
    model, values = side.card.build()
    base_elems = {"series_stiffness", "bilinear"}
    found = [name for name, e in EFFECTS.items()
             if e.elements and all(el and model.has(el) for el in e.elements)
             and not set(e.elements) <= base_elems]
    return found, model, values, {n: r.get("stderr") for n, r in side.card.params.items()}


def _words(effect: str, found: str, changes: list) -> str:
    if not changes:
        return f"{effect}: found {found}; no size of it to compare"
    parts = []
    for c in changes:
        name = c.quantity.split(": ", 1)[-1]
        if c.u_before is None or c.u_after is None:
            # a parameter one side's fit does not determine (the effect does not show in its
            # tests: a by-pass that never opens there) has no size to compare
            which = " and ".join(w for w, u in (("before", c.u_before), ("after", c.u_after))
                                 if u is None)
            parts.append(f"{name} {c.before:.4g} -> {c.after:.4g} {c.unit} (not determined "
                         f"{which}: its tests do not show it)")
            continue
        u = "" if c.uncertainty_pct is None else f" +- {2 * c.uncertainty_pct:.1f} %"
        parts.append(f"{name} {c.before:.4g} -> {c.after:.4g} {c.unit} "
                     f"({c.change_pct:+.1f} %{u}, {c.verdict})")
    head = {"both": "found before and after", "before only": "found before only (gone after?)",
            "after only": "found after only (new)"}[found]
    return f"{effect}: {head}: " + "; ".join(parts)


def diagnosed_changes(before: Side, after: Side, budget: float | None = 25.0,
                      tolerance_pct: float | None = None) -> DiagnosedChanges:
    """What changed in physical terms between two characterisations of one damper.

    Each campaign is diagnosed (:func:`dampfit.fitting.diagnosis.diagnose`, at most ``budget``
    seconds of search each); a card's effects are those of its model.  Both sides are then
    fitted with one model, the before side's final model with every effect found after added,
    so that an effect found on one side only is sized on the other too (a play that grew
    from nothing, a gas spring that fell to nothing).  Each effect's parameters are compared as
    every other quantity of the comparison is: the change with the two fits' combined
    uncertainty and its verdict.  A card's model is not refitted: an effect its model lacks is
    said without a size.

    Parameters
    ----------
    before, after : Side
        The two characterisations.
    budget : float or None
        Seconds of effect search per diagnosis.
    tolerance_pct : float, optional
        The change allowed [%] (the verdicts as in :func:`compare`).

    Returns
    -------
    DiagnosedChanges
    """
    from dampfit.fitting.effects import EFFECTS
    from dampfit.fitting.identify import identify
    from dampfit.models.params import ModelError

    tol = None if tolerance_pct is None else tolerance_pct / 100.0
    fb, mb, vb, sb = _found(before, budget)
    fa, _, va, sa = _found(after, budget)
    notes = []
    union = mb
    for e in fa:
        if e not in fb and e in EFFECTS:
            try:
                union = EFFECTS[e].extend(union)
            except ModelError as exc:
                notes.append(f"{e}, found after only, cannot sit on {mb.name}: {exc}")
    fits = []
    for side, values in ((before, vb), (after, va)):
        if side.campaign is not None:
            start = {k: v for k, v in values.items() if k in union.params.names()}
            res = identify(side.campaign, union, start=start, progress=False)
            fits.append((res.values, res.stderr, union))
        else:
            model, vals = side.card.build()
            se = {n: r.get("stderr") for n, r in side.card.params.items()}
            fits.append((vals, se, model))
            if model.name != union.name:
                notes.append(f"{side.label} is a card of {model.name}: the effects its model "
                             "lacks are said without a size")
    effects = []
    own = ((fb, vb, sb), (fa, va, sa))   # each side's own diagnosis: its effects and fit

    def sized(side: int, e: str, p: str, fit) -> tuple:
        """A parameter's value and standard error on one side: the common fit's, else (a
        common fit that could not size it: its covariance singular) the side's own
        diagnosis's, when that found the effect."""
        v, se, _ = fit
        if p in v and se.get(p) is not None:
            return float(v[p]), se.get(p)
        found, ov, os_ = own[side]
        if e in found and p in ov and os_.get(p) is not None:
            return float(ov[p]), os_.get(p)
        return (float(v[p]) if p in v else None), None

    for e in dict.fromkeys(fb + fa):
        found = "both" if e in fb and e in fa else "before only" if e in fb else "after only"
        changes = []
        for p in EFFECTS[e].params if e in EFFECTS else ():
            (b, ub), (a, ua) = sized(0, e, p, fits[0]), sized(1, e, p, fits[1])
            if b is None or a is None:
                continue
            m0 = fits[0][2]
            unit = m0.params[p].unit if p in m0.params else ""
            changes.append(_change(f"{e}: {p}", "diagnosis", unit, b, ub, a, ua, tol))
        effects.append({"effect": e, "found": found, "changes": [c.to_dict() for c in changes],
                        "said": _words(e, found, changes)})
    return DiagnosedChanges(found_before=fb, found_after=fa, model=union.name, effects=effects,
                            notes=notes)


def compare(before: Side, after: Side, velocities=None, tolerance_pct: float | None = None,
            velocities_from: str | None = None) -> Comparison:
    """Compare two characterisations of one damper (module docstring).

    Parameters
    ----------
    before, after : Side
        From :func:`read_side`.
    velocities : sequence of float, optional
        The rated velocities [m/s]; default the ladder within the speeds both sides tested.
    tolerance_pct : float, optional
        The change allowed [%].
    velocities_from : str, optional
        Where the velocities come from, for the report.

    Returns
    -------
    Comparison

    Raises
    ------
    CompareError
        No velocity both sides were tested at.
    """
    tol = None if tolerance_pct is None else tolerance_pct / 100.0
    rb, ra = before.speed_range(), after.speed_range()
    lo = max(r[0] for r in (rb, ra) if r) if (rb or ra) else None
    hi = min(r[1] for r in (rb, ra) if r) if (rb or ra) else None
    if velocities is None:
        velocities = [v * 1e-3 for v in LADDER_MMS
                      if lo is None or (lo / 1.05 <= v * 1e-3 <= hi * 1.05)]
        velocities_from = velocities_from or (
            "the EN 13802-style ladder of en13802-routine within the speeds both sides were "
            "tested at" if lo is not None else "the EN 13802-style ladder")
        if not velocities and lo is not None:
            # no ladder velocity in the tested range (a campaign at one speed): the speeds the
            # two sides were tested at, one per 5 % cluster
            tested = sorted(t.nominal.velocity for side in (before, after)
                            if side.campaign is not None for t in side.campaign.tests
                            if t.nominal is not None and lo / 1.05 <= t.nominal.velocity
                            <= hi * 1.05)
            for v in tested:
                if not velocities or v > velocities[-1] * 1.05:
                    velocities.append(v)
            if velocities:
                velocities_from = ("the speeds both sides were tested at (no velocity of the "
                                   "EN 13802-style ladder lies within them)")
        if not velocities:
            raise CompareError(f"no rated velocity of the ladder lies within the speeds both "
                               f"sides were tested at ({lo * 1e3:.3g}-{hi * 1e3:.3g} mm/s): give "
                               "--velocities")
    cmp = Comparison(before, after, tolerance_pct=tolerance_pct,
                     velocities_from=velocities_from or "given")
    for v in velocities:
        for direction, sign in (("rebound", 1.0), ("compression", -1.0)):
            fb, ub = _with_uncertainty(before.card, _force_at(sign * v))
            fa, ua = _with_uncertainty(after.card, _force_at(sign * v))
            c = _change(f"force at {v * 1e3:.4g} mm/s, {direction}", f"{v * 1e3:.4g} mm/s", "N",
                        abs(fb), ub, abs(fa), ua, tol)
            c.extrapolated = lo is not None and not (lo / 1.05 <= v <= hi * 1.05)
            c.velocity, c.direction = v, direction
            cmp.changes.append(c)
    vb, va = before.card.build()[1], after.card.build()[1]
    for name, what in ((_stiffness(vb), "series stiffness"), ("f_c", "dry friction")):
        if name and name in vb and name in va:
            (b, ub), (a, ua) = (_with_uncertainty(before.card, _param(name)),
                                _with_uncertainty(after.card, _param(name)))
            unit = before.card.params.get(name, {}).get("unit", "")
            cmp.changes.append(_change(what, name, unit, b, ub, a, ua, tol))
    if before.campaign is not None and after.campaign is not None:
        pairs = _shared_tests(before.campaign, after.campaign)
        _measured_forces(cmp, pairs, before, after, tol)
        for tb, ta in pairs:
            eb = _cycle_energies(tb) * before.referral(tb)[0]
            ea = _cycle_energies(ta) * after.referral(ta)[0]
            if len(eb) and len(ea):
                u = [float(np.std(e, ddof=1) / math.sqrt(len(e))) if len(e) > 1 else None
                     for e in (eb, ea)]
                cmp.changes.append(_change(
                    "energy per cycle", f"{tb.name}: {tb.nominal.amplitude * 1e3:.3g} mm, "
                    f"{tb.nominal.frequency:.3g} Hz", "J", float(np.mean(eb)), u[0],
                    float(np.mean(ea)), u[1], tol))
        if not pairs:
            cmp.notes.append("no test of the same amplitude and frequency on both sides: the "
                             "energies per cycle are not compared")
    else:
        cmp.notes.append("a card on one side: the energies per cycle (measured loops) are "
                         "compared between campaigns only")
    tb_, ta_ = before.temperature_c, after.temperature_c
    if before.correction or after.correction:
        ref = next((s.reference_c for s in (before, after) if s.reference_c is not None), None)
        cmp.notes.append("temperatures over the evaluated cycles: before "
                         + ("-" if tb_ is None else f"{tb_:.1f} degC") + ", after "
                         + ("-" if ta_ is None else f"{ta_:.1f} degC")
                         + ("" if ref is None else f"; both referred to {ref:.1f} degC")
                         + f"; before {before.correction or 'not corrected'}; after "
                         f"{after.correction or 'not corrected'}"
                         + ("; the measured forces and energies per cycle of each test "
                            "referred through the side's model (its run at the reference "
                            "temperature over its run at the test's)" if ref is not None else ""))
    elif tb_ is not None or ta_ is not None:
        cmp.notes.append("temperatures over the evaluated cycles: before "
                         + ("-" if tb_ is None else f"{tb_:.1f} degC") + ", after "
                         + ("-" if ta_ is None else f"{ta_:.1f} degC")
                         + ("; not corrected (no thermal_fade in the model): a change of the "
                            "oil's temperature shows as a change of damping"
                            if "thermal_fade" not in before.card.model else
                            "; the model's law is taken at its reference temperature t_ref"))
    return cmp


def figure_png(cmp: Comparison) -> bytes:
    """Before against after: the quasi-static F-v curves over each other, and the loops of up
    to three shared tests (campaigns only).

    Parameters
    ----------
    cmp : Comparison

    Returns
    -------
    bytes
        A PNG.
    """
    from dampfit.common.figures import png, pyplot
    from dampfit.models.simulation import quasi_static_force

    plt = pyplot()
    pairs = (_shared_tests(cmp.before.campaign, cmp.after.campaign)
             if cmp.before.campaign is not None and cmp.after.campaign is not None else [])
    pick = pairs[:: max(1, len(pairs) // 3)][:3]
    fig, axes = plt.subplots(1, 1 + len(pick), figsize=(5 + 4 * len(pick), 4.2), squeeze=False)
    ax = axes[0][0]
    vmax = max([c.velocity for c in cmp.changes if c.velocity] or [0.3])
    v = np.linspace(-vmax, vmax, 301)
    for side, style in ((cmp.before, "-"), (cmp.after, "--")):
        m, vals = side.card.build()
        ax.plot(v * 1e3, quasi_static_force(m.compile(vals), v) / 1e3, style,
                label=f"{'before' if side is cmp.before else 'after'}: {side.label[-30:]}")
    ax.set(xlabel="velocity [mm/s]", ylabel="force [kN]", title="quasi-static characteristic")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    for k, (tb, ta) in enumerate(pick, start=1):
        a = axes[0][k]
        for t, style, lab in ((tb, "-", "before"), (ta, "--", "after")):
            t0, t1 = t.evaluated if t.evaluated else (t.t[0], t.t[-1])
            sel = (t.t >= t0) & (t.t <= t1)
            a.plot(t.x[sel] * 1e3, t.force[sel] / 1e3, style, lw=0.8, label=lab)
        a.set(xlabel="displacement [mm]", ylabel="force [kN]", title=tb.name[:40])
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    fig.tight_layout()
    return png(fig)


def write_report(cmp: Comparison, folder, force: bool = False):
    """The HTML page of a comparison: the verdict, the table, the picture.

    Parameters
    ----------
    cmp : Comparison
    folder : str or pathlib.Path
        The report folder.
    force : bool
        Overwrite an existing page.

    Returns
    -------
    pathlib.Path
        The page.
    """
    from dampfit.common import html as H

    rows = [[c.label(), f"{c.before:.5g}", f"{c.after:.5g}", c.unit, f"{c.change_pct:+.2f} %",
             "-" if c.uncertainty_pct is None else f"{SIGNIFICANT * c.uncertainty_pct:.2f} %",
             c.verdict + (" (extrapolated)" if c.extrapolated else "")] for c in cmp.changes]
    verdict = (f"{len(cmp.exceeded)} change(s) beyond the tolerance of {cmp.tolerance_pct:g} %: "
               + "; ".join(c.label() for c in cmp.exceeded) if cmp.exceeded else
               "no change beyond the tolerance" if cmp.tolerance_pct is not None else
               f"{sum(c.verdict == 'significant' for c in cmp.changes)} change(s) beyond "
               "twice their combined uncertainty")
    secs = [("Verdict", f"<p>{H.esc(verdict)}</p><p>before: {H.esc(cmp.before.label)}; after: "
                        f"{H.esc(cmp.after.label)}; rated velocities: "
                        f"{H.esc(cmp.velocities_from)}</p>"),
            ("Changes", H.table(rows, ["quantity", "before", "after", "unit", "change",
                                       "+-2u", "verdict"])),
            ("Notes", H.notes(cmp.notes, kind="note") if cmp.notes else "<p>none</p>")]
    return H.write_report(Path(folder), "dampfit compare", secs,
                          {"before_after.png": figure_png(cmp)}, force=force)
