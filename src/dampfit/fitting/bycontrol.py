r"""Fitting a device with a control input (MR damper: coil current I or command voltage u)
operating point by operating point, then each parameter against the input.

1. **Groups.** The campaign's tests are grouped by their operating point
   (:attr:`bench.campaign.Test.control`): inputs within 2 % of each other (and within 0.1 % of
   the largest input near zero) are one operating point, its value the mean of its tests'.
2. **Per group.** The model (``bingham``: F = f_c sign(x') + c0 x' + f0, the offset f0 fitted
   per test; ``bouc_wen``: F = alpha k x + (1 - alpha) k z + c0 x') is identified on the
   group's tests by :func:`fitting.identify.identify` (same objective, autocorrelation-aware
   standard errors), from starting values read off the group's F-v data.
3. **Against the input.** Each varied parameter p_g of the G groups is fitted by a polynomial
   :math:`p(u) = \sum_{j \le m} a_j u^j`, m = min(order, G - 1) <= 2, by weighted least squares
   with weights :math:`1 / \sigma_g^2` (the group fits' standard errors); the coefficient
   covariance is :math:`(V^T W V)^{-1}` scaled by the Birge ratio
   :math:`\max(1, \chi^2 / (G - m - 1))` when the points scatter more than their errors say.
   ``law="table"`` keeps the group values as a table instead.

The result reports itself (text table, JSON, a matplotlib plot of each parameter against the
input) and makes a damper card with a ``control`` section (docs/card-schema.md).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dampfit import models
from dampfit.common.notes import Note, kind_of, said_once
from dampfit.bench.campaign import Campaign, Test
from dampfit.models.control import QUANTITY_UNIT, ControlLaw, ParamLaw

from dampfit.fitting.fitoptions import FitOptions
from dampfit.fitting.identify import FitError, FitResult, identify

REL_TOL = 0.02


@dataclass
class GroupFit:
    """One operating point: its input (SI), its tests, and the model fitted to them."""

    value: float
    spread: float               # largest within-test standard deviation of the input
    tests: list[str]
    result: FitResult
    # held-out NRMSE of the group's tests (set by the diagnosis; dimensionless)
    holdout_nrmse: float | None = None

    @property
    def nrmse(self) -> float:
        """The group fit's overall NRMSE (RMS residual over the RMS measured force,
        dimensionless) read from its metrics.
        """
        return float(self.result.metrics["nrmse"])


def group_by_control(campaign: Campaign, rel_tol: float = REL_TOL
                     ) -> tuple[str, list[tuple[float, list[Test]]]]:
    """The input quantity and the operating points of a campaign: (value, tests), ascending.

    Parameters
    ----------
    campaign : Campaign
        The tests; each must carry a control input of one quantity (current [A] or voltage [V]).
    rel_tol : float
        Relative tolerance within which two inputs are one operating point (default 0.02).
    """
    missing = [t.name for t in campaign.tests if t.control is None]
    if missing:
        raise FitError(f"{len(missing)} test(s) have no control input ({', '.join(missing[:4])}"
                       f"{' ...' if len(missing) > 4 else ''}): give a current/voltage column, "
                       "a file name that states it (mr_0.87V_...) or --control")
    qs = {t.control.quantity for t in campaign.tests}
    if len(qs) > 1:
        raise FitError(f"the tests mix control inputs ({', '.join(sorted(qs))}): one device is "
                       "driven by a current or by a voltage, not both")
    tests = sorted(campaign.tests, key=lambda t: t.control.value)
    top = max(abs(t.control.value) for t in tests)
    groups: list[list[Test]] = []
    for t in tests:
        if groups:
            ref = float(np.mean([g.control.value for g in groups[-1]]))
            if abs(t.control.value - ref) <= max(rel_tol * abs(ref), 1e-3 * top, 1e-12):
                groups[-1].append(t)
                continue
        groups.append([t])
    return qs.pop(), [(float(np.mean([t.control.value for t in g])), g) for g in groups]


def bingham_start(tests: list[Test]) -> dict[str, float]:
    """f_c and c0 from the steady cycles: F - median(F) regressed on [sign(v), v] where the
    rod moves faster than 30 % of its peak speed (away from the pre-yield corners).

    Parameters
    ----------
    tests : list of Test
        The group's tests (displacement [m], force [N]; velocity [m/s] taken from the channel or
        differentiated).
    """
    rows, rhs = [], []
    for t in tests:
        s = t.steady()
        v = s.channels.get("velocity")
        if v is None:
            v = np.gradient(s.x, s.t)
        f = s.force - np.median(s.force)
        m = np.abs(v) > 0.3 * np.abs(v).max()
        rows.append(np.column_stack([np.sign(v[m]), v[m]]))
        rhs.append(f[m])
    A, b = np.vstack(rows), np.concatenate(rhs)
    (fc, c0), *_ = np.linalg.lstsq(A, b, rcond=None)
    return {"f_c": float(max(fc, 1.0)), "c0": float(max(c0, 20.0))}


def start_values(model: models.DamperModel, tests: list[Test]) -> dict[str, float]:
    """Starting values for the Bingham, Herschel-Bulkley, Bouc-Wen, Spencer or LuGre parameters
    from the group's data.

    Parameters
    ----------
    model : DamperModel
        The model whose parameters are started (``bingham``, ``herschel_bulkley``,
        ``bouc_wen``, ``spencer``, ``lugre`` or ``lugre_play``).
    tests : list of Test
        The group's tests; for Bouc-Wen their nominal amplitudes [m] set the yield displacement.
    """
    b = bingham_start(tests)
    names = set(model.params.names())
    out = {k: v for k, v in b.items() if k in names}
    if "m_hb_rebound" in names:
        # Herschel-Bulkley: the Bingham line's force at the top speed met by c |v|^m there,
        # m = 0.7 (a concave post-yield branch)
        v_top = max(t.nominal.velocity for t in tests if t.nominal is not None)
        m = 0.7
        c = b["c0"] * v_top ** (1.0 - m)
        out.update({"c_hb_rebound": c, "c_hb_compression": c, "m_hb_rebound": m,
                    "m_hb_compression": m})
    if "k_bw" in names:
        # a yield displacement z_y = 1 / (beta + gamma) of 3 % of the smallest amplitude,
        # alpha 2 %, gamma = beta / 3
        amp = min(t.nominal.amplitude for t in tests if t.nominal is not None)
        zy = max(0.03 * amp, 1e-5)
        out.update({"alpha_bw": 0.02, "beta_bw": 0.75 / zy, "gamma_ratio_bw": 1.0 / 3.0,
                    "k_bw": b["f_c"] / zy / 0.98})
    if "alpha_sp" in names:
        # Spencer: the same yield displacement (n = 2, beta = gamma: z_y^2 = A / (2 gamma)),
        # c1 ten times c0 (the post-yield slope c0 c1 / (c0 + c1) and the yield force
        # alpha z_y c1 / (c0 + c1) those of the Bingham start), k0 a tenth of the secant
        # stiffness f_c / amplitude
        amp = min(t.nominal.amplitude for t in tests if t.nominal is not None)
        zy = max(0.03 * amp, 1e-5)
        pr = model.params
        A = pr["a_sp"].value if "a_sp" in names else 300.0
        n = pr["n_sp"].value if "n_sp" in names else 2.0
        c0 = 1.1 * b["c0"]
        out = {k: v for k, v in out.items() if k != "c0"}
        out.update({"c0_sp": c0, "c1_sp": 10.0 * c0, "alpha_sp": 1.1 * b["f_c"] / zy,
                    "k0_sp": 0.1 * b["f_c"] / amp, "gamma_sp": A / (2.0 * zy ** n),
                    "beta_ratio_sp": 1.0})
    if "sigma0_lg" in names:
        # LuGre: the Bingham line's friction as the Coulomb level, a breakaway 20 % above it
        # over a Stribeck velocity of a fifth of the top speed, the bristles sliding after 3 %
        # of the smallest amplitude, the viscous friction the Bingham slope, a play of 1 %
        amp = min(t.nominal.amplitude for t in tests if t.nominal is not None)
        v_top = max(t.nominal.velocity for t in tests if t.nominal is not None)
        zs = max(0.03 * amp, 1e-5)
        out.update({"fc_lg": b["f_c"], "fs_lg": 1.2 * b["f_c"], "vs_lg": 0.2 * v_top,
                    "sigma0_lg": b["f_c"] / zs})
        if "sigma2" in names:
            out["sigma2"] = b["c0"]
        if model.params["play_lg"].vary:
            out["play_lg"] = 0.01 * amp
        if "fc_lg_compression" in names:
            out.update({"fc_lg_compression": b["f_c"], "fs_lg_compression": 1.2 * b["f_c"]})
    return out


def spencer_from_bouc_wen(model: models.DamperModel, tests: list[Test],
                          bw_values: dict | None = None) -> dict[str, float]:
    """Starting values for Spencer's model that reproduce a Bouc-Wen fit of the same tests:
    with c1 large the internal point hardly moves and Spencer's model is the standard
    Bouc-Wen one, alpha z the hysteretic force (1 - alpha_bw) k_bw z_bw, the elastic share
    alpha_bw k_bw the accumulator stiffness k1, c0 the Bouc-Wen c0; the yield displacement
    kept (z_y of Spencer's z = A times Bouc-Wen's) at Spencer's exponent, and c1 twenty times
    the force over the top speed (y moving at a twentieth of the rod).

    Parameters
    ----------
    model : DamperModel
        A model with the spencer element.
    tests : list of Test
        The tests (a Bouc-Wen fit of them is made when ``bw_values`` is None).
    bw_values : dict, optional
        A Bouc-Wen fit's values.

    Returns
    -------
    dict
    """
    from dampfit.fitting.identify import SEARCH_FTOL

    if bw_values is None:
        bw = models.get_model("bouc_wen")
        bw_values = identify(Campaign(list(tests)), bw, start=start_values(bw, tests),
                             progress=False, ftol=SEARCH_FTOL).values
    v = bw_values
    pr = model.params
    A = pr["a_sp"].value
    n = pr["n_sp"].value
    k, a = v["k_bw"], v["alpha_bw"]
    zy_bw = (v.get("a_bw", 1.0) / (v["beta_bw"] * (1.0 + v["gamma_ratio_bw"]))) \
        ** (1.0 / v.get("n_bw", 1.0))
    zy = A * zy_bw / v.get("a_bw", 1.0)
    v_top = max(t.nominal.velocity for t in tests if t.nominal is not None)
    f_top = (1.0 - a) * k * zy_bw + v["c0"] * v_top
    ratio = 1.0
    return {"alpha_sp": (1.0 - a) * k * zy_bw / zy, "c0_sp": max(v["c0"], 1.0),
            "k0_sp": max(0.01 * a * k, 1.0), "c1_sp": 20.0 * f_top / v_top,
            "gamma_sp": A / (zy ** n * (1.0 + ratio)), "beta_ratio_sp": ratio,
            "k1": a * k}


def fit_from_data(data, model: models.DamperModel, tests: list[Test], **kw) -> FitResult:
    """``model`` fitted from starting values read off the data (:func:`start_values`); a
    model with Spencer's element also from a Bouc-Wen fit mapped onto it
    (:func:`spencer_from_bouc_wen`), the better fit kept (its parameters have several
    valleys).

    Parameters
    ----------
    data : Campaign or Prepared
        What to fit.
    model : DamperModel
    tests : list of Test
        The tests (for the starting values).
    **kw
        Further arguments of :func:`identify`.

    Returns
    -------
    FitResult
    """
    res = identify(data, model, start=start_values(model, tests), **kw)
    if "alpha_sp" in model.params.names():
        res2 = identify(data, model, start=spencer_from_bouc_wen(model, tests), **kw)
        if res2.metrics["nrmse"] < res.metrics["nrmse"]:
            res = res2
    return res


def fit_law(u, y, s, order: int) -> ParamLaw:
    """Weighted polynomial fit of y(u) (errors s, None where unknown) of order <= order.

    Parameters
    ----------
    u : sequence of float
        The operating points' inputs (SI: A or V).
    y : sequence of float
        The parameter's value at each point (in its own SI unit).
    s : sequence of float or None
        Standard error of each value; the fit is weighted by 1 / s^2 only when all are known.
    order : int
        The largest polynomial order asked for; capped at len(u) - 1.
    """
    u, y = np.asarray(u, float), np.asarray(y, float)
    m = min(order, len(u) - 1)
    V = np.vander(u, m + 1, increasing=True)
    sig = np.array([np.nan if v is None else v for v in s], dtype=float)
    weighted = bool(np.all(np.isfinite(sig) & (sig > 0)))
    w = 1.0 / sig ** 2 if weighted else np.ones(len(u))
    N = V.T @ (w[:, None] * V)
    try:
        Ninv = np.linalg.inv(N)
    except np.linalg.LinAlgError:
        raise FitError("the control law cannot be fitted: the operating points coincide") from None
    a = Ninv @ (V.T @ (w * y))
    r = y - V @ a
    dof = len(u) - m - 1
    cov = None
    if weighted:
        chi2 = float(r @ (w * r))
        cov = Ninv * (max(1.0, chi2 / dof) if dof > 0 else 1.0)
    elif dof > 0:
        cov = Ninv * float(r @ r) / dof
    se = [None] * (m + 1) if cov is None else [float(math.sqrt(max(c, 0.0)))
                                               for c in np.diag(cov)]
    return ParamLaw("polynomial", list(map(float, a)), se,
                    None if cov is None else cov.tolist())


def monotonic(y) -> str:
    """How a sequence changes along the operating points: "rising", "falling", "not
    monotonic" (strictly), or "one point".

    Parameters
    ----------
    y : sequence of float
        The values, ordered by ascending input.
    """
    d = np.diff(np.asarray(y, float))
    if len(d) == 0:
        return "one point"
    if np.all(d > 0):
        return "rising"
    if np.all(d < 0):
        return "falling"
    return "not monotonic"


@dataclass
class ControlFit:
    """A device fitted per operating point, each varied parameter against the control input:
    the model, the input quantity ("current" or "voltage"), the group fits in ascending input,
    the control law, the polynomial order (-1 for a table) and the warnings.
    """
    model: models.DamperModel
    quantity: str
    groups: list[GroupFit]
    law: ControlLaw
    order: int
    warnings: list[str] = field(default_factory=list)

    @property
    def unit(self) -> str:
        """The SI unit of the control input (A or V)."""
        return QUANTITY_UNIT[self.quantity]

    def varied(self) -> list[str]:
        """The damper parameters fitted per group (the ones the law describes)."""
        return list(self.law.laws)

    def to_dict(self) -> dict:
        """The JSON of ``dampfit fit --by-control``: per group its input, spread, tests,
        NRMSE, the varied parameters with standard errors and units, the load-cell offsets
        [N] and the strong correlations (abs > 0.9); the control law, whether each parameter
        rises or falls with the input, the RMS of the groups' NRMSEs and the warnings.
        """
        g_rows = []
        for g in self.groups:
            r = g.result
            g_rows.append({"input": g.value, "unit": self.unit, "input_spread": g.spread,
                           "tests": g.tests, "nrmse": g.nrmse, "converged": r.converged,
                           "holdout_nrmse": g.holdout_nrmse,
                           "yield_force_n": r.yield_force(),
                           "params": {k: {"value": r.values[k], "stderr": r.stderr.get(k),
                                          "unit": self.model.params[k].unit}
                                      for k in self.varied()},
                           "offsets_n": dict(r.offsets), "warnings": list(r.warnings),
                           # Bouc-Wen's parameters trade against each other: said here
                           "correlation": {f"{a},{b}": c for (a, b), c in r.correl.items()
                                           if abs(c) > 0.9}})
        return {"model": self.model.name, "input": self.quantity, "unit": self.unit,
                "order": self.order, "groups": g_rows, "control": self.law.to_dict(),
                "monotonic": {k: monotonic([g.result.values[k] for g in self.groups])
                              for k in self.varied()},
                "nrmse": float(np.sqrt(np.mean([g.nrmse ** 2 for g in self.groups]))),
                "warnings": list(self.warnings)}

    def report(self, doc: dict | None = None) -> str:
        """The text the command prints: one row per operating point (input, tests, NRMSE,
        parameters with standard errors), the law of each parameter against the input and the
        warnings.

        Parameters
        ----------
        doc : dict, optional
            The result of :meth:`to_dict`, when already made (otherwise made here).
        """
        doc = doc or self.to_dict()
        u = self.unit
        names = self.varied()
        lines = [f"fit {self.model.name} per operating point: {len(self.groups)} {self.quantity} "
                 f"level(s), {sum(len(g.tests) for g in self.groups)} test(s); NRMSE "
                 f"{100 * doc['nrmse']:.2f} % overall"]
        head = f"  {'input [' + u + ']':>12} {'tests':>5} {'NRMSE':>7}"
        for k in names:
            head += f" {k + ' [' + self.model.params[k].unit + ']':>24}"
        lines.append(head)
        for g in self.groups:
            row = f"  {g.value:12.4g} {len(g.tests):5d} {100 * g.nrmse:6.2f}%"
            for k in names:
                v, s = g.result.values[k], g.result.stderr.get(k)
                row += f" {v:>12.5g} +- {s if s is not None else float('nan'):<8.2g}"
            lines.append(row)
        lines.append(f"  law against the {self.quantity} u [{u}]:")
        for k, law in self.law.laws.items():
            if law.kind == "polynomial":
                terms = " + ".join(
                    f"({a:.5g} +- {se:.2g}) u^{j}" if se is not None else f"{a:.5g} u^{j}"
                    for j, (a, se) in enumerate(zip(law.coefficients, law.stderr or
                                                    [None] * len(law.coefficients))))
                lines.append(f"    {k} = {terms.replace(' u^0', '')}")
            else:
                lines.append(f"    {k}: table at {len(law.points)} inputs")
            lines.append(f"      {doc['monotonic'][k]} with the {self.quantity}")
        lines += [f"warning: {w}" for w in said_once(doc["warnings"])]
        return "\n".join(lines)

    def plot(self, path, force: bool = False) -> Path:
        """Each parameter against the input: the group values with their standard errors and
        the fitted law (PNG), written atomically to ``path``.

        Parameters
        ----------
        path : str or Path
            The PNG file to write.
        force : bool
            Overwrite an existing file.
        """
        from dampfit.common.output import atomic_write

        return atomic_write(path, self.figure_png(), force=force)

    def figure_png(self) -> bytes:
        """The picture of :meth:`plot` as PNG bytes (for a report page)."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        names = self.varied()
        fig, axes = plt.subplots(1, len(names), figsize=(4.2 * len(names), 3.4), squeeze=False)
        u = np.array([g.value for g in self.groups])
        uu = np.linspace(u.min(), u.max(), 200) if len(u) > 1 else u
        for ax, k in zip(axes[0], names):
            y = [g.result.values[k] for g in self.groups]
            e = [g.result.stderr.get(k) or 0.0 for g in self.groups]
            ax.errorbar(u, y, yerr=e, fmt="o", capsize=3, label="per operating point")
            law = self.law.laws[k]
            ax.plot(uu, [law(x) for x in uu], "-", label=law.kind)
            ax.set_xlabel(f"{self.quantity} [{self.unit}]")
            ax.set_ylabel(f"{k} [{self.model.params[k].unit}]")
            ax.grid(alpha=0.3)
        axes[0][0].legend(fontsize=8)
        fig.suptitle(f"{self.model.name}: parameters against the {self.quantity}")
        fig.tight_layout()
        import io

        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=110)
        plt.close(fig)
        return buf.getvalue()

    def card(self, data_paths=(), reference: float | None = None):
        """A damper card: the parameters at ``reference`` (default the highest operating
        point's), the control section with the laws and the inputs' range.

        Parameters
        ----------
        data_paths : iterable of str or Path
            The measured files or folders, hashed (SHA-256) into the card's provenance.
        reference : float, optional
            The input (A or V) whose nearest operating point gives the card's parameter values.
        """
        from dampfit.models.card import Card, sha256
        from dampfit.common.version import tool_version

        g = self.groups[-1] if reference is None else min(
            self.groups, key=lambda q: abs(q.value - reference))
        values = self.law.values_at(g.value, dict(g.result.values))
        files = []
        for p in data_paths:
            pp = Path(p)
            for f in ([pp] if pp.is_file() else sorted(x for x in pp.rglob("*") if x.is_file())):
                files.append({"file": str(f), "sha256": sha256(f)})
        doc = self.to_dict()
        prov = {"tool_version": tool_version(), "data": files,
                "method": f"fitted per operating point ({len(self.groups)} {self.quantity} "
                          f"levels), each parameter against the {self.quantity} "
                          f"({'table' if self.order < 0 else 'polynomial of order <= ' + str(self.order)})",
                "fit": {"nrmse": doc["nrmse"], "groups": doc["groups"],
                        "warnings": list(self.warnings)},
                "control_reference": {"value": g.value, "unit": self.unit}}
        offs = [v for q in self.groups for v in q.result.offsets.values()]
        meas = {"offset": {"value": float(np.mean(offs)) if offs else 0.0, "unit": "N",
                           "stderr": None, "doc": "mean of the per-test load-cell offsets"}}
        stderr = {k: self.law.laws[k].std(g.value) for k in self.law.laws}
        return Card.from_values(self.model, values, stderr, measurement=meas, provenance=prov,
                                control=self.law)


def fit_by_control(campaign: Campaign, /, model="bingham", order: int = 1,
                   law: str = "polynomial", options: FitOptions | None = None,
                   **overrides) -> ControlFit:
    """Group by operating point, fit ``model`` per group, fit each varied parameter against
    the input (``law`` "polynomial" of ``order`` <= 2, or "table").

    Parameters
    ----------
    campaign : Campaign
        The tests, each with a control input.
    model : str
        The model's name (``bingham`` or ``bouc_wen``).
    order : int
        Polynomial order of each parameter's law against the input, 0 to 2.
    law : str
        "polynomial" or "table".
    options : FitOptions, optional
        How each operating point is fitted (:class:`~dampfit.fitting.fitoptions.FitOptions`;
        here its ``progress`` is off unless given, its ``start`` a further start for every
        group, e.g. the model's fit at another operating point: each group keeps the better of
        it and the starts read off its own data).
    **overrides
        Its fields to change.
    """
    o = FitOptions.of(options, **({"progress": False, **overrides} if options is None
                                  else overrides))
    points_per_cycle, offsets, progress, threads = (o.points_per_cycle, o.offsets,
                                                    o.progress, o.threads)
    fixed, start = o.fixed, o.start
    if law not in ("polynomial", "table"):
        raise FitError(f"law {law!r}: expected polynomial or table")
    if law == "polynomial" and not 0 <= order <= 2:
        raise FitError(f"control law order {order}: expected 0, 1 or 2 (a low-order polynomial)")
    m = models.get_model(model)
    quantity, groups = group_by_control(campaign)
    warnings = []
    if len(groups) < 2:
        warnings.append(Note("fit.control", f"one operating point only ({groups[0][0]:.4g} "
                             f"{QUANTITY_UNIT[quantity]}): the parameters are constant in the "
                             "law"))
    fits = []
    for u, tests in groups:
        sub = Campaign(list(tests))
        res = fit_from_data(sub, m, tests, points_per_cycle=points_per_cycle, offsets=offsets,
                            fixed=fixed, progress=progress, threads=threads)
        if start:
            # (a knee read off the data at one current can be a valley away from the one a
            # neighbouring current's fit found: an MR law's knee at zero field is a fraction
            # of a mm/s)
            r2 = identify(sub, m, start={k: v for k, v in start.items() if k in m.params},
                          fixed=fixed, points_per_cycle=points_per_cycle, offsets=offsets,
                          progress=progress, threads=threads)
            if r2.metrics["cost"] < res.metrics["cost"]:
                res = r2
        spread = max(t.control.spread for t in tests)
        fits.append(GroupFit(u, spread, [t.name for t in tests], res))
        for w in res.warnings:
            warnings.append(Note(kind_of(w), f"at {u:.4g} {QUANTITY_UNIT[quantity]}: {w}"))
    names = [p.name for p in m.damper_params if p.vary and p.name not in (fixed or {})]
    us = [g.value for g in fits]
    laws = {}
    for k in names:
        y = [g.result.values[k] for g in fits]
        if law == "table":
            laws[k] = ParamLaw("table", points=us, values=y, unit=m.params[k].unit)
        else:
            pl = fit_law(us, y, [g.result.stderr.get(k) for g in fits], order)
            pl.unit = m.params[k].unit
            laws[k] = pl
    ctl = ControlLaw(quantity, laws, (min(us), max(us)),
                     note=f"fitted per operating point at {len(us)} {quantity} level(s)")
    return ControlFit(m, quantity, fits, ctl, order if law == "polynomial" else -1, warnings)


# the coefficients of Spencer's model that follow the input in the paper, and their slopes
SPENCER_AFFINE = (("alpha_sp", "alpha_b_sp"), ("c0_sp", "c0_b_sp"), ("c1_sp", "c1_b_sp"))


@dataclass
class JointFit:
    """Spencer's model in the paper's form fitted over every operating point at once (the
    ``spencer_input`` model: alpha, c0 and c1 affine in the input, every other parameter one
    value for all inputs), beside the per-point fits it was started from.

    Attributes
    ----------
    result : FitResult
        The joint fit (each test simulated at its own input).
    per_point : ControlFit
        The Spencer fits per operating point (``fit_by_control(model="spencer", order=1)``).
    quantity : str
        ``"current"`` or ``"voltage"``.
    groups : list of dict
        Per operating point: ``input``, ``tests``, ``nrmse`` of the joint model on its tests
        and ``nrmse_per_point`` of the point's own fit (dimensionless).
    """

    result: FitResult
    per_point: ControlFit
    quantity: str
    groups: list[dict]

    def to_dict(self) -> dict:
        """The JSON: the joint model's parameters (with the affine laws spelled out), its
        NRMSE per operating point beside the per-point fits'.

        Returns
        -------
        dict
        """
        v, se = self.result.values, self.result.stderr
        unit = QUANTITY_UNIT[self.quantity]
        return {"model": self.result.model.name, "input": self.quantity, "unit": unit,
                "nrmse": self.result.metrics["nrmse"],
                "params": {k: {"value": v[k], "stderr": se.get(k),
                               "unit": self.result.model.params[k].unit} for k in v},
                "affine": {a: {"at_zero": v[a], "slope": v[b],
                               "unit": f"{self.result.model.params[a].unit} per {unit}"}
                           for a, b in SPENCER_AFFINE},
                "groups": self.groups,
                "per_point_nrmse_rms": float(np.sqrt(np.mean(
                    [g["nrmse_per_point"] ** 2 for g in self.groups])))}


def fit_joint(campaign: Campaign, points_per_cycle: int = 100, offsets: str = "per_test",
              progress: bool = False, threads: int | None = None,
              fixed: dict[str, float] | None = None,
              per_point: ControlFit | None = None) -> JointFit:
    r"""Spencer's model as the paper identifies it (Spencer, Dyke, Sain and Carlson 1997):
    one parameter set for every operating point, alpha, c0 and c1 affine in the input,

    .. math:: \alpha = \alpha_a + \alpha_b u, \quad c_0 = c_{0a} + c_{0b} u, \quad
              c_1 = c_{1a} + c_{1b} u

    fitted to every test at once, each at its own input (the ``spencer_input`` model; the
    filter ``eta_sp`` is not seen at a constant input and stays as given).  Started from the
    per-point Spencer fits: each affine law's intercept and slope from their straight line,
    every other parameter their median.

    Parameters
    ----------
    campaign : Campaign
        Tests at two or more operating points, each with its control input.
    points_per_cycle, offsets, progress, threads, fixed
        As for :func:`fit_by_control`.
    per_point : ControlFit, optional
        The per-point Spencer fits when already made.

    Returns
    -------
    JointFit

    Raises
    ------
    FitError
        When the campaign has fewer than two operating points.
    """
    pp = per_point or fit_by_control(campaign, model="spencer", order=1,
                                     points_per_cycle=points_per_cycle, offsets=offsets,
                                     progress=progress, threads=threads, fixed=fixed)
    if len(pp.groups) < 2:
        raise FitError("a joint fit of the input laws needs two operating points or more")
    m = models.get_model("spencer_input")
    start = {}
    for k in m.params.names():
        vals = [g.result.values[k] for g in pp.groups if k in g.result.values]
        if vals:
            start[k] = float(np.median(vals))
    us = np.array([g.value for g in pp.groups])
    for a, b in SPENCER_AFFINE:
        y = np.array([g.result.values[a] for g in pp.groups])
        slope, icpt = np.polyfit(us, y, 1)
        start[a], start[b] = float(icpt), float(slope)
        if icpt < m.params[a].min:
            # a straight line through the points that would cross below the bound: through
            # the lowest point instead, at that slope
            start[a] = float(max(y[0] - slope * us[0], m.params[a].min))
    res = identify(campaign, m, start=start, fixed=fixed, points_per_cycle=points_per_cycle,
                   offsets=offsets, progress=progress, threads=threads)
    by_test = {r["name"]: r for r in res.per_test}
    groups = []
    for g in pp.groups:
        rows = [by_test[n]["nrmse"] for n in g.tests if n in by_test]
        # (the campaign's convention: the RMS of its tests' NRMSEs)
        groups.append({"input": g.value, "tests": list(g.tests),
                       "nrmse": float(math.sqrt(np.mean(np.square(rows)))) if rows else None,
                       "nrmse_per_point": g.nrmse})
    return JointFit(res, pp, pp.quantity, groups)
