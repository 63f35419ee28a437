"""Figures and the self-contained HTML report of a fit (and, later, of a diagnosis).

Figures: for each test the force-displacement and force-velocity loops, measured against
simulated; residual maps (residual against velocity, displacement, time since the last
reversal, and test time); the parameter correlation matrix; the F-v characteristic (measured
peak forces and the fitted law).  PNGs are written beside ``report.html``, which embeds them
(base64), so the HTML file alone is the whole report.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from dampfit.common import html as H
from dampfit.common.output import atomic_write
from dampfit.common.notes import collapse_warnings, said_once
from dampfit.common.figures import png as _png
from dampfit.common.figures import pyplot as _plt
from dampfit.models.signals import time_since_reversal


def loops_figure(ft, sim, offset: float, title: str = ""):
    """Measured and simulated force-displacement and force-velocity loops of one
    test (mm, mm/s, kN), the fitted samples only.

    Parameters
    ----------
    ft : FitTest
        The prepared test.
    sim : numpy.ndarray
        Simulated force [N] on the test's samples.
    offset : float
        Load-cell offset [N] added to the simulation.
    title : str
        The figure's title (default the test's name).
    """
    plt = _plt()
    m = ft.mask
    v = ft.dxdt()
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.8))
    ax[0].plot(ft.x[m] * 1e3, ft.force[m] / 1e3, ".", ms=2, color="0.45", label="measured")
    ax[0].plot(ft.x[m] * 1e3, (sim[m] + offset) / 1e3, "-", lw=1.2, color="C3", label="simulated")
    ax[0].set_xlabel("displacement [mm]")
    ax[0].set_ylabel("force [kN]")
    ax[1].plot(v[m] * 1e3, ft.force[m] / 1e3, ".", ms=2, color="0.45", label="measured")
    ax[1].plot(v[m] * 1e3, (sim[m] + offset) / 1e3, "-", lw=1.2, color="C3", label="simulated")
    ax[1].set_xlabel("velocity [mm/s]")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=7, loc="upper left")
    fig.suptitle(title or ft.name, fontsize=10)
    fig.tight_layout()
    return fig


def residual_maps_figure(tests, sims, offsets):
    """Residual (simulated + offset - measured, in % of each test's force RMS)
    against velocity, displacement, time since the last reversal and test time, all tests on
    one figure.

    Parameters
    ----------
    tests : list of FitTest
        The prepared tests.
    sims : list of numpy.ndarray
        Simulated force [N] of each test.
    offsets : dict
        Load-cell offset [N] by test name (0 when absent).
    """
    plt = _plt()
    fig, ax = plt.subplots(2, 2, figsize=(11, 7))
    for k, (ft, s) in enumerate(zip(tests, sims)):
        m = ft.mask
        r = (s[m] + offsets.get(ft.name, 0.0) - ft.force[m]) / ft.rms * 100
        v = ft.dxdt()
        tsr = time_since_reversal(ft.t, v)[m]
        c = f"C{k % 10}"
        kw = dict(s=2, color=c, alpha=0.5, label=ft.name if k < 20 else None)
        ax[0, 0].scatter(v[m] * 1e3, r, **kw)
        ax[0, 1].scatter(ft.x[m] * 1e3, r, **kw)
        ax[1, 0].scatter(tsr, r, **kw)
        ax[1, 1].scatter(ft.t[m] + ft.test.start_s, r, **kw)
    for a, lab in zip(ax.flat, ["velocity [mm/s]", "displacement [mm]",
                                "time since last reversal [s]", "test time [s]"]):
        a.set_xlabel(lab)
        a.set_ylabel("residual [% of test force RMS]")
        a.axhline(0, color="k", lw=0.6)
        a.grid(alpha=0.3)
    ax[1, 0].set_xscale("symlog", linthresh=0.05)
    ax[1, 0].set_xlim(left=0)
    ax[0, 0].legend(fontsize=6, markerscale=4, ncol=2)
    fig.suptitle("Residual maps (simulated - measured)", fontsize=10)
    fig.tight_layout()
    return fig


def correlation_figure(names, correl):
    """The fitted parameters' correlation matrix as a colour map, coefficients
    printed (blank where unknown).

    Parameters
    ----------
    names : list of str
        The varied parameters.
    correl : dict
        Correlation coefficient by sorted name pair.
    """
    plt = _plt()
    n = len(names)
    C = np.eye(n)
    for i, a in enumerate(names):
        for j, b in enumerate(names):
            if i != j:
                C[i, j] = correl.get(tuple(sorted((a, b))), np.nan)
    fig, ax = plt.subplots(figsize=(1.0 + 0.55 * n, 0.8 + 0.5 * n))
    im = ax.imshow(C, vmin=-1, vmax=1, cmap="RdBu_r")
    ax.set_xticks(range(n), names, rotation=60, ha="right", fontsize=7)
    ax.set_yticks(range(n), names, fontsize=7)
    for i in range(n):
        for j in range(n):
            if np.isfinite(C[i, j]):
                ax.text(j, i, f"{C[i, j]:.2f}", ha="center", va="center", fontsize=6)
    fig.colorbar(im, ax=ax, shrink=0.8)
    ax.set_title("parameter correlation", fontsize=9)
    fig.tight_layout()
    return fig


def fv_figure(points, law_v, law_f, title="F-v characteristic"):
    """Measured rebound and compression forces at mid-stroke (kN) against each test's peak
    velocity (mm/s, compression plotted at negative speed), with the fitted law's curve.

    Parameters
    ----------
    points : list of tuple
        Per test (peak velocity [m/s], rebound force [N], compression force [N], ...) at
        mid-stroke, as :func:`~dampfit.fitting.identify.peak_points` gives them.
    law_v : array_like
        Velocities [m/s] of the law's curve.
    law_f : array_like
        Forces [N] of the law's curve.
    title : str
        The figure's title.
    """
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4))
    if points:
        v = np.array([p[0] for p in points]) * 1e3
        ax.plot(v, [p[1] / 1e3 for p in points], "o", color="C0", label="measured rebound")
        ax.plot(-v, [p[2] / 1e3 for p in points], "s", color="C1", label="measured compression")
    ax.plot(np.asarray(law_v) * 1e3, np.asarray(law_f) / 1e3, "-", color="C3", label="fitted law")
    ax.axhline(0, color="k", lw=0.5)
    ax.axvline(0, color="k", lw=0.5)
    ax.set_xlabel("velocity [mm/s] (+ = rebound)")
    ax.set_ylabel("force [kN] (+ = tension)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return fig


def law_curve(model, values, v_max: float):
    """The model's quasi-static force-velocity curve: 401 velocities [m/s] from
    -v_max to v_max and the force [N] at each.

    Parameters
    ----------
    model : DamperModel
        The fitted model.
    values : dict
        Its parameter values (SI).
    v_max : float
        Largest speed [m/s].
    """
    from dampfit.models.simulation import quasi_static_force

    v = np.linspace(-v_max, v_max, 401)
    f = quasi_static_force(model.compile(values), v)
    return v, f


def fit_figures(res) -> dict[str, bytes]:
    """All figures of a fit as PNG bytes, by file name.

    Parameters
    ----------
    res : FitResult
        The fit.
    """
    from dampfit.fitting.identify import peak_points

    figs = {}
    order = sorted(range(len(res.tests)), key=lambda i: -res.per_test[i]["nrmse"])
    for _rank, i in enumerate(order):
        ft = res.tests[i]
        pt = res.per_test[i]
        figs[f"loops_{i + 1:02d}_{_safe(ft.name)}.png"] = _png(loops_figure(
            ft, res.sims[i], res.offsets.get(ft.name, 0.0),
            f"{ft.name}: A = {ft.amplitude * 1e3:.3g} mm, f = {ft.frequency:.4g} Hz, "
            f"v = {ft.velocity * 1e3:.4g} mm/s, NRMSE {100 * pt['nrmse']:.2f} %"))
    figs["residual_maps.png"] = _png(residual_maps_figure(res.tests, res.sims, res.offsets))
    vary = [k for k, v in res.stderr.items() if v is not None]
    if len(vary) >= 2:
        figs["correlation.png"] = _png(correlation_figure(vary, res.correl))
    pts = peak_points(res.tests)
    vmax = max((p[0] for p in pts), default=0.1) * 1.2
    lv, lf = law_curve(res.model, res.values, vmax)
    figs["fv_characteristic.png"] = _png(fv_figure(pts, lv, lf))
    return figs


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name)[:60]


def fit_sections(res, doc: dict) -> list[tuple[str, str]]:
    """The HTML sections of a fit's report: the result (model, NRMSE, R², method),
    the parameter table with standard errors, the warnings and the per-test errors.

    Parameters
    ----------
    res : FitResult
        The fit.
    doc : dict
        Its JSON (:meth:`FitResult.to_dict`).
    """
    rows = [[k, f"{v['value']:.6g}", v["unit"],
             "-" if v["stderr"] is None else f"{v['stderr']:.3g}",
             "-" if not v["stderr"] else f"{100 * v['stderr'] / abs(v['value']):.2g} %"]
            for k, v in doc["params"].items()]
    s = [("Result", f"<p>model <b>{H.esc(doc['model'])}</b>, overall NRMSE "
                    f"<b>{100 * doc['metrics']['nrmse']:.2f} %</b>, R² "
                    f"{doc['metrics']['r2']:.5f}, converged: {doc['converged']}, "
                    f"{doc['elapsed_s']:.1f} s. Method: {H.esc(doc['method'])}</p>"),
         ("Parameters (SI)", H.table(rows, ["parameter", "value", "unit", "std. error",
                                           "relative"]))]
    if doc["warnings"]:
        s.append(("Warnings", H.notes(said_once(doc["warnings"]))))
    pt = [[p["name"], f"{p['amplitude_mm']:.3g}", f"{p['frequency_hz']:.4g}",
           f"{p['velocity_mms']:.4g}", f"{100 * p['nrmse']:.2f}",
           f"{100 * p['peak_force_error']:+.2f}",
           "-" if p["energy_error"] is None else f"{100 * p['energy_error']:+.2f}",
           f"{p['offset_n']:.1f}"] for p in doc["metrics"]["per_test"]]
    s.append(("Per test", H.table(pt, ["test", "A [mm]", "f [Hz]", "v [mm/s]", "NRMSE [%]",
                                      "peak force error [%]", "energy error [%]",
                                      "offset [N]"])))
    return s


def write_fit_report(res, doc: dict, folder, force: bool = False) -> Path:
    """Write a fit's report folder: ``fit.json``, the figures (PNG) and the
    self-contained ``report.html``; returns the HTML file's path.

    Parameters
    ----------
    res : FitResult
        The fit.
    doc : dict
        Its JSON (:meth:`FitResult.to_dict`).
    folder : str or Path
        The folder to write (created when absent).
    force : bool
        Overwrite an existing report.
    """
    folder = Path(folder)
    figs = fit_figures(res)
    (folder).mkdir(parents=True, exist_ok=True)
    atomic_write(folder / "fit.json", json.dumps(doc, indent=2, default=float) + "\n", force=True)
    return H.write_report(folder, f"dampfit fit: {doc['model']}", fit_sections(res, doc), figs,
                          force=force)


def _finish(fig, ax, xlabel: str, ylabel: str, legend_size: int = 8):
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=legend_size)
    fig.tight_layout()
    return fig


def static_force_figure(static: dict):
    """Static force of every test against the gas pressure in its name, with the fitted line.

    Parameters
    ----------
    static : dict
        The diagnosis's static forces (see ``diagnosis.residual.static_forces``): ``tests``
        with their static force [N] and the gas pressure [Pa] their names state, and the
        fitted line ``gas_fit``.
    """
    plt = _plt()
    rows = [r for r in static["tests"] if r.get("gas_pressure_pa") is not None]
    if not rows:
        return None
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    p = np.array([r["gas_pressure_pa"] for r in rows]) / 6894.757
    f = np.array([r["static_force_n"] for r in rows])
    ax.plot(p, f, "o", label="static force of a test")
    g = static.get("gas_fit")
    if g:
        pp = np.linspace(0, p.max() * 1.05, 50)
        ax.plot(pp, g["zero_error_n"] + g["slope_n_per_pa"] * pp * 6894.757, "-",
                label=f"zero {g['zero_error_n']:+.1f} N, area {g['area_m2'] * 1e6:.1f} mm²")
    return _finish(fig, ax, "gas pressure in the name [psi]", "static force [N] (+ tension)", 8)


def temperature_figure(fit, trends: list[dict]):
    """Measured over simulated energy per cycle against the temperature channel.

    Parameters
    ----------
    fit : FitResult
        The fit whose simulated cycle energies are compared.
    trends : list of dict
        The diagnosis's temperature trends (with their ``tests``).
    """
    from dampfit.fitting.diagnosis import cycle_energies

    names = {n for tr in trends for n in tr["tests"]}
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    drawn = False
    for ft, s in zip(fit.tests, fit.sims):
        if ft.name not in names:
            continue
        Wm, T = cycle_energies(ft, ft.force)
        Ws, _ = cycle_energies(ft, s)
        if len(T) and np.all(Ws > 0):
            ax.plot(T - 273.15, 100 * (Wm / Ws - 1), ".", label=ft.name[:40])
            drawn = True
    if not drawn:
        plt.close(fig)
        return None
    return _finish(fig, ax, "temperature channel [°C]", "measured / model energy per cycle - 1 [%]", 7)


def write_diagnosis_report(d, doc: dict, folder: Path, force: bool = False) -> Path:
    """The diagnosis in words and pictures: base residual maps, what is wrong, the findings
    with their gains, static force, temperature, the final model's loops and residuals.

    Parameters
    ----------
    d : Diagnosis
        The diagnosis.
    doc : dict
        Its JSON.
    folder : Path
        The folder to write.
    force : bool
        Overwrite an existing report.
    """

    figs = {"base_residual_maps.png": _png(residual_maps_figure(
        d.base_fit.tests, d.base_fit.sims, d.base_fit.offsets))}
    figs.update({f"final_{k}": v for k, v in fit_figures(d.final_fit).items()})

    sf = static_force_figure(doc["static_force"])
    if sf is not None:
        figs["static_force.png"] = _png(sf)
    if doc["temperature"]:
        tf = temperature_figure(d.base_fit, doc["temperature"])
        if tf is not None:
            figs["temperature.png"] = _png(tf)
    from dampfit.fitting.diagnosis.document import verdict_lines, worst_test

    verdict = "<ul>" + "".join(f"<li>{H.esc(v)}</li>" for v in verdict_lines(doc)) + "</ul>"
    w = worst_test(doc)
    if w is not None:
        names = [t.name for t in d.final_fit.tests]
        key = (f"final_loops_{names.index(w['name']) + 1:02d}_{_safe(w['name'])}.png"
               if w["name"] in names else None)
        if key in figs:
            verdict += H.figure(key, figs[key], f"the test met worst, {w['name']}: measured "
                                "against the final model's force")
    secs = [("Verdict", verdict),
            ("Base model", f"<p>{H.esc(doc['base_model'])}: NRMSE "
                           f"{100 * doc['base_metrics']['nrmse']:.2f} %, held-out "
                           f"{100 * doc['base_metrics']['holdout_nrmse']:.2f} %"
                           + ("" if doc["base_metrics"].get("holdout_nrmse_alike") is None else
                              f" ({100 * doc['base_metrics']['holdout_nrmse_alike']:.2f} % "
                              "refitted on each fold the way every candidate is: the figure "
                              "the findings are judged against)")
                           + "</p>"),
            ("What is wrong", "<ul>" + "".join(f"<li>{H.esc(w['text'])}</li>"
                                                for w in doc["wrong"]) + "</ul>"),
            ("Findings", H.table([[f["effect"], ", ".join(f"{k}={v['value']:.4g} {v['unit']}"
                                                         for k, v in f["params"].items()),
                                  f"{100 * f['gain']['nrmse_before']:.2f} -> "
                                  f"{100 * f['gain']['nrmse_after']:.2f}",
                                  f"{100 * f['gain']['holdout_nrmse_before']:.2f} -> "
                                  f"{100 * f['gain']['holdout_nrmse_after']:.2f}",
                                  ", ".join(f["alternatives"]) or "-", f["evidence"]]
                                 for f in doc["findings"]],
                                ["effect", "parameters", "NRMSE [%]", "held-out [%]",
                                 "alternatives", "evidence"]) if doc["findings"] else
             "<p>no effect accepted</p>"),
            ("Static force", f"<p>{H.esc(doc['static_force']['text'])}</p>"),
            ("The lab's preprocessing", "<ul>" + "".join(
                f"<li>{H.esc(r['text'])}</li>" for r in doc["lab_preprocessing"]) + "</ul>"
             if doc.get("lab_preprocessing") else "<p>none stated: the files are taken as "
                                                  "exported unfiltered</p>"),
            ("Temperature", "<ul>" + "".join(f"<li>{H.esc(t['text'])}</li>"
                                             for t in doc["temperature"]) + "</ul>"
             if doc["temperature"] else "<p>no test changed temperature by more than "
                                        "5 K</p>"),
            ("Named causes not accepted", "<ul>" + "".join(
                f"<li>{H.esc(r['text'])}</li>" for r in doc.get("rejected", []))
             + "</ul>" if doc.get("rejected") else "<p>none</p>"),
            ("Device", _device_html(doc.get("device") or {})),
            ("Unexplained", "<p>" + H.esc(doc["unexplained"] or "nothing: no structure "
                                                 "left that the residual maps show") + "</p>"),
            ("Scores", H.table([[s["effect"], f"{100 * s['score']:.1f} %"]
                               for s in doc["scores"][0]["scores"]],
                              ["effect", "share of the base residual it can explain "
                               "(score test, first step)"]) if doc["scores"] else "")]
    if d.control is not None:
        figs["control.png"] = d.control.figure_png()
        ref = doc["control_reference"]
        secs.append(("Control input", f"<p>effects searched at {ref['input']:.4g} {ref['unit']} "
                     f"({ref['tests']} tests); the final model fitted at each of the "
                     f"{ref['operating_points']} operating points:</p><pre>"
                     + H.esc(d.control.report()) + "</pre>"))
    if doc.get("warnings"):
        by: dict[str, list[str]] = {}
        kinds = list(doc.get("warning_kinds") or [])
        kinds += [""] * (len(doc["warnings"]) - len(kinds))
        for w_, k in collapse_warnings(doc["warnings"], kinds):
            by.setdefault(k.split(".", 1)[0], []).append(w_)
        heads = {"fit": ("Warnings on the base model's fit (not on the final card)"
                         if d.control is None else "Warnings on the fits"),
                 "ingest": "Warnings on the data", "diagnosis": "Warnings on the diagnosis"}
        for i, (k, ws) in enumerate(by.items()):
            secs.insert(2 + i, (heads.get(k, "Warnings"), H.notes(ws)))
    p = H.write_report(Path(folder), "dampfit diagnosis", secs, figs, force=force)
    return p


def _device_html(dev: dict) -> str:
    """The device family chosen first (its candidates' held-out NRMSE in a table) and what
    the device is in words."""
    out = ""
    if dev.get("why"):
        out += "<p>" + H.esc(dev["why"]) + "</p>"
    rows = [[r["family"], r["model"],
             "-" if r.get("holdout_nrmse") is None else f"{100 * r['holdout_nrmse']:.2f} %",
             "-" if r.get("yield_force_n") is None else f"{r['yield_force_n']:.4g} N"]
            for r in dev.get("families", [])]
    if len(rows) > 1:
        out += H.table(rows, ["family", "model", "held-out NRMSE", "yield force"])
    return out + "<p>" + H.esc(dev.get("summary") or "a hydraulic damper (no dry-friction "
                                "device signature)") + "</p>"

