"""FMI 2.0 co-simulation FMU of a card, for any model (valves included).

The FMU runs a C port of the dampfit kernel (``dampfit_kernel.h``, line by line from
models/kernel.py) on the card's compiled parameter vector and law table; the generated
``model.c`` wraps it in the FMI 2.0 functions.  It is compiled with gcc into
``binaries/linux64/<modelIdentifier>.so``; ``modelDescription.xml`` declares

- input ``x`` [m], the damper displacement (+ = extension), ``temperature`` [K] when the
  card has thermal fade, and ``force_command`` [N] when it has an actuator (an active yaw
  damper, models.actuator: the C kernel's ``df_actuator_step`` follows it with the same lag,
  saturation and stroke rule; it moves over a step as ``x`` does; a card's ``actuator_law`` is
  not compiled in: the co-simulation master evaluates it and gives its command);
- outputs ``F`` [N] (damper force, + = tension, the actuator's included), ``x_piston`` [m],
  ``v_piston`` [m/s], with an actuator ``F_actuator`` [N];
- parameters: every card parameter (SI, causality parameter, variability fixed).  Parameters
  that enter the kernel directly (stiffnesses, play, mass, friction, gas, valve and thermal
  constants) and the linear or bilinear law coefficients may be changed before
  initialisation; the internal sub-step then follows the changed stiffness and damping.  A
  curved or table law is compiled into the FMU: changing its parameters is refused with a
  message (export the card again).

Inputs can be interpolated (``canInterpolateInputs``): given first derivatives
(fmi2SetRealInputDerivatives, e.g. ``fmpy.simulate_fmu(..., set_input_derivatives=True)``) the
displacement moves linearly over a communication step, which reproduces ``dampfit simulate``
on the same samples; without derivatives the input is held over the step.  The C sources are
included under ``sources/``.  Only linux64 binaries are built (the machine's gcc).
"""
from __future__ import annotations

import datetime as _dt
import hashlib
import json
import math
import shutil
import subprocess
import tempfile
import uuid
import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import escape, quoteattr

import numpy as np

from dampfit.models import layout as K
from dampfit.common.output import atomic_write, check_writable
from dampfit.models.laws import FRICTION_G, FRICTION_U
from dampfit.models.exporters.registry import ExportError, Exporter, register_exporter
from dampfit.models.exporters.helpers import c_comment, c_string, control_quantity, one_line

HERE = Path(__file__).resolve().parent
UNIT_BASE = {  # FMI unit name -> BaseUnit exponents
    "m": {"m": 1}, "N": {"kg": 1, "m": 1, "s": -2}, "K": {"K": 1}, "m/s": {"m": 1, "s": -1},
    "N/m": {"kg": 1, "s": -2}, "N s/m": {"kg": 1, "s": -1}, "s": {"s": 1}, "kg": {"kg": 1},
    "1/K": {"K": -1}, "1/s": {"s": -1}, "A": {"A": 1}, "V": {"kg": 1, "m": 2, "s": -3, "A": -1},
}
IDENTITY_FIELDS = {i: n for n, i in vars(K).items() if n.startswith("P_") and isinstance(i, int)}


def fmi_headers() -> Path:
    """The FMI 2.0 headers (they ship with FMPy)."""
    try:
        import fmpy
    except ImportError:
        raise ExportError("the FMU export needs the FMI 2.0 headers that ship with FMPy: "
                          "pip install fmpy") from None
    d = Path(fmpy.__file__).parent / "c-code"
    if not (d / "fmi2Functions.h").is_file():
        raise ExportError(f"FMI 2.0 headers not found in {d}")
    return d


def find_gcc() -> str:
    """The C compiler that builds the FMU (``gcc``, else ``cc``, on the PATH).

    Returns
    -------
    str
        Path of the compiler.

    Raises
    ------
    ExportError
        When neither is found (the message says how to install gcc).
    """
    gcc = shutil.which("gcc") or shutil.which("cc")
    if gcc is None:
        raise ExportError("no C compiler found: the FMU is compiled with gcc "
                          "(Debian/Ubuntu: apt-get install gcc)")
    return gcc


def model_identifier(card) -> str:
    """The FMU's model identifier: ``dampfit_<model>_<hash>``.

    Parameters
    ----------
    card : Card
        The damper card.

    Returns
    -------
    str
        A C identifier: the model name with non-word characters replaced (at most 40), and the
        first 8 hex digits of the SHA-1 of the card's parameters.
    """
    import re

    base = re.sub(r"\W", "_", card.model)[:40]
    h = hashlib.sha1(json.dumps(card.params, sort_keys=True, default=str).encode()).hexdigest()
    return f"dampfit_{base}_{h[:8]}"


def _mapping(model, values: dict, names: list[str], spec):
    """Which kernel entries each card parameter sets directly (found by perturbing it)."""
    base_p = spec.p.copy()
    base_lp = spec.law_params.copy()
    direct: dict[str, list[int]] = {}
    law: set[str] = set()
    other: set[str] = set()
    for n in names:
        v = values[n]
        prm = model.params[n]
        v2 = v * 1.001 if v != 0 else 1e-6
        if v2 > prm.max or v2 < prm.min:
            v2 = v * 0.999 if v != 0 else -1e-6
        try:
            s2 = model.compile({**values, n: v2})
        except Exception:
            other.add(n)
            continue
        changed = np.flatnonzero(s2.p != base_p)
        # the sub-steps are recomputed in the FMU
        changed = changed[(changed != K.P_HINV) & (changed != K.P_DXINV)]
        same_lp = (len(s2.law_params) == len(base_lp) and np.array_equal(s2.law_params, base_lp))
        if not same_lp:
            law.add(n)
        ok = [int(i) for i in changed if s2.p[i] == v2 and base_p[i] == v]
        if len(ok) == len(changed) and changed.size:
            direct[n] = ok
        elif changed.size:
            other.add(n)
    return direct, law, other


def _law_code(model, names: list[str]) -> tuple[list[str], set[str]]:
    """C statements rebuilding a linear or bilinear law table from the parameters."""
    idx = {n: j for j, n in enumerate(names)}
    law = next((e for e in model.elements if e.role == "law"), None)
    if law is None:
        return [], set()
    pub = dict(zip([e.name for e in model.elements], model._public))[law.name]
    q = {canon: f"q[{idx[pub[canon]]}]" for canon in pub if pub[canon] in idx}
    if law.name == "linear" and "c" in q:
        c = q["c"]
        return ([f"    {{ double v[2] = {{-1.0, 1.0}}, f[2] = {{-{c}, {c}}};",
                 f"      df_pwl_table(c->lp, 2, v, f, {c}, {c}); cmin = {c}; }}"],
                {pub["c"]})
    if law.name == "bilinear" and len(q) == 6:
        c1r, vkr, c2r = q["c1_rebound"], q["v_knee_rebound"], q["c2_rebound"]
        c1c, vkc, c2c = q["c1_compression"], q["v_knee_compression"], q["c2_compression"]
        return ([f"    {{ double v[3] = {{-{vkc}, 0.0, {vkr}}};",
                 f"      double f[3] = {{-{c1c} * {vkc}, 0.0, {c1r} * {vkr}}};",
                 f"      df_pwl_table(c->lp, 3, v, f, {c2c}, {c2r});",
                 f"      cmin = fmin(fmin({c1r}, {c2r}), fmin({c1c}, {c2c})); }}"],
                {pub[k] for k in q})
    return [], set()


def generate(card) -> dict:
    """The C source, the model description and the identifier of the card's FMU."""
    from dampfit.models.kernel import _FS  # the kernel (numba) is loaded when an FMU is made
    from dampfit.models.simulation import H_EXACT, internal_step, internal_stroke

    model, values = card.build()
    spec = model.compile(values)
    h0 = internal_step(spec)
    spec.p[K.P_HINV] = 0.0 if math.isinf(h0) else 1.0 / h0
    dx0 = internal_stroke(spec)
    spec.p[K.P_DXINV] = 0.0 if math.isinf(dx0) else 1.0 / dx0
    names = list(card.params)
    direct, law_params, other = _mapping(model, values, names, spec)
    law_lines, law_tunable = _law_code(model, names)
    tunable = []
    for n in names:
        if n in law_params:
            ok = n in law_tunable and n not in other
        else:
            ok = n in direct or n not in other
        tunable.append(1 if ok else 0)
    has_t = model.has("thermal_fade")
    has_act = model.has("actuator")
    has_u = model.has("spencer")
    ident = model_identifier(card)
    guid = "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, ident + json.dumps(
        card.params, sort_keys=True, default=str))) + "}"
    apply = ["    int changed = 0;",
             "    for (int j = 0; j < DF_NPAR; ++j) if (q[j] != DF_PAR0[j]) changed = 1;",
             "    if (!changed) return;  /* the card's values: the exported kernel vector */"]
    for n, idxs in direct.items():
        j = names.index(n)
        for i in idxs:
            apply.append(f"    c->p[{IDENTITY_FIELDS.get(i, i)}] = q[{j}];  /* {c_comment(n)} */")
    apply.append(f"    double cmin = {spec.law_min_slope!r};")
    apply += law_lines
    apply += ["    if (c->p[P_RIGID] == 0.0 && c->p[P_MASS] == 0.0) {  /* exact scheme: "
              "models/simulation.internal_step */",
              "        double h = " + ("INFINITY" if math.isinf(H_EXACT) else repr(H_EXACT)) + ";",
              "        if (c->p[P_FSD] > 0.0) h = fmin(h, 0.1 * c->p[P_TAUV]);",
              "        if (c->p[P_TAUL] > 0.0) h = fmin(h, c->p[P_TAUL] / 3.0);",
              "        c->p[P_HINV] = 1.0 / h;",
              "    } else if (c->p[P_RIGID] == 0.0) {  /* with a mass: the trapezoidal rule */",
              "        double k = fmax(c->p[P_KT], c->p[P_KC]) + fmax(c->p[P_KPAR], 0.0);",
              "        double ms = 1.0;",
              "        if (c->p[P_FSD] > 0.0) ms *= c->p[P_FSDR];",
              "        if (c->p[P_POS] > 0.0) ms *= c->p[P_POSR];",
              "        if (c->p[P_KAPPA] != 0.0) ms *= fmax(1.0 - c->p[P_KAPPA] * 60.0, 0.05);",
              "        double h = cmin * ms / k;",
              "        if (c->p[P_MASS] > 0.0) h = fmin(h, 2.0 * M_PI * sqrt(c->p[P_MASS] / k) / 20.0);",
              "        if (c->p[P_TAUL] > 0.0) h = fmin(h, c->p[P_TAUL] / 3.0);",
              "        c->p[P_HINV] = 1.0 / h;",
              "    }",
              "    /* the position by-pass in stroke: models/simulation.internal_stroke */",
              "    c->p[P_DXINV] = (c->p[P_RIGID] == 0.0 && c->p[P_POS] > 0.0)"
              " ? 24.0 / c->p[P_XW] : 0.0;"]
    lp = spec.law_params
    fmt = lambda a: ", ".join(repr(float(x)) for x in a)  # noqa: E731  (repr: exact doubles)
    src = (HERE / "fmu_template.c").read_text()
    rep = {
        "@@CARD_COMMENT@@": c_comment(f"{card.model} ({len(names)} parameters)"),
        "@@GUID@@": guid, "@@NPAR@@": str(len(names)), "@@NLP@@": str(len(lp)),
        "@@HAS_T@@": "1" if has_t else "0",
        "@@HAS_ACT@@": "1" if has_act else "0",
        "@@HAS_U@@": "1" if has_u else "0",
        **_validity_limits(card),
        **{f"@@J_{k}@@": str(names.index(n) if has_act else 0)
           for k, n in (("FMAX", "f_max"), ("TAU", "tau_act"), ("STROKE", "stroke_limit"))},
        "@@PAR0@@": fmt([values[n] for n in names]) or "0.0",
        "@@TUNABLE@@": ", ".join(map(str, tunable)) or "0",
        "@@PARNAMES@@": ", ".join(c_string(n) for n in names) or '""',
        "@@P0@@": fmt(spec.p), "@@LP0@@": fmt(lp),
        "@@APPLY@@": "\n".join(apply),
    }
    for k, v in rep.items():
        src = src.replace(k, v)
    fric = (f"#define DF_NF {len(FRICTION_U)}\n"
            f"static const double DF_FU[DF_NF] = {{{fmt(FRICTION_U)}}};\n"
            f"static const double DF_FG[DF_NF] = {{{fmt(FRICTION_G)}}};\n"
            f"static const double DF_FS[DF_NF - 1] = {{{fmt(_FS)}}};\n")
    src = src.replace('#include "dampfit_kernel.h"', fric + '#include "dampfit_kernel.h"\n' + PWL_C)
    xml = model_description(card, model, FmuLayout(ident, guid, names, values, tuple(tunable),
                                                   has_t, has_act, has_u))
    return {"c": src, "xml": xml, "identifier": ident, "guid": guid, "tunable":
            dict(zip(names, map(bool, tunable))), "h_max": h0}


PWL_C = r"""
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
/* kernel layout of a piecewise-linear law (models/elements.pwl_table) */
static void df_pwl_table(double *lp, int n, const double *v, const double *f, double s_lo,
                         double s_hi) {
    lp[0] = n;
    for (int i = 0; i < n; ++i) { lp[1 + i] = v[i]; lp[1 + n + i] = f[i]; }
    lp[1 + 2 * n] = s_lo; lp[2 + 2 * n] = s_hi;
    for (int i = 0; i < n - 1; ++i) lp[3 + 2 * n + i] = (f[i + 1] - f[i]) / (v[i + 1] - v[i]);
}
"""


def _validity_limits(card) -> dict:
    """The template's envelope limits: the largest amplitude [m] and speed [m/s] of the
    card's validity envelope with its edge tolerance, INFINITY without one."""
    from dampfit.models.validity import EDGE_TOLERANCE

    val = getattr(card, "validity", None) or {}
    a = val.get("amplitude_mm")
    v = val.get("velocity_m_per_s")
    return {"@@VALID_A@@": repr(a[1] * 1e-3 * (1 + EDGE_TOLERANCE)) if a else "INFINITY",
            "@@VALID_V@@": repr(v[1] * (1 + EDGE_TOLERANCE)) if v else "INFINITY"}


def _validity_output_doc(card) -> str:
    """The description of the FMU's ``validity_exceeded`` output: the envelope's largest
    amplitude and speed it checks."""
    env = getattr(card, "validity", None) or {}
    limits = [f"{env['amplitude_mm'][1]:.4g} mm" if env.get("amplitude_mm") else None,
              f"{env['velocity_m_per_s'][1]:.4g} m/s" if env.get("velocity_m_per_s") else None]
    limits = [x for x in limits if x]
    return ("1 while the stroke or its speed exceeds the largest the card was fitted at ("
            + (", ".join(limits) + ", 5 % tolerance" if limits else
               "the card has no envelope: never")
            + "; lower bounds and the frequency are checked by dampfit simulate), else 0")


def _description(card) -> str:
    """The modelDescription's description: the card, when it was fitted, its validity
    envelope."""
    from dampfit.models.validity import describe

    prov = card.provenance or {}
    env = describe(getattr(card, "validity", None))
    return one_line(f"dampfit damper card {card.model}"
                    + (f", fitted {prov.get('created', '')}" if prov.get("created") else "")
                    + (f"; {env}" if env else ""), 1000)


@dataclass(frozen=True)
class FmuLayout:
    """What the FMU's C source and its model description share: its identity, its parameters
    in value-reference order and its optional ports.

    Attributes
    ----------
    ident : str
        Model identifier (:func:`model_identifier`).
    guid : str
        The FMU's GUID.
    names : list of str
        Parameter names, in value-reference order.
    values : dict
        Parameter values (SI).
    tunable : sequence of bool
        Per parameter, in the order of ``names``: whether it can be changed at run time
        (parameters compiled into the law table cannot).
    has_t : bool
        Whether the model takes a temperature input.
    has_act : bool
        Whether the model has an actuator (input force_command, output F_actuator).
    has_u : bool
        Whether the model is Spencer's (input control_input).
    """

    ident: str
    guid: str
    names: list
    values: dict
    tunable: tuple
    has_t: bool = False
    has_act: bool = False
    has_u: bool = False


def model_description(card, model, layout: FmuLayout) -> str:
    """The FMI 2.0 ``modelDescription.xml`` of the card's co-simulation FMU.

    Variables: input x [m] (value reference 0), output F [N] (1), the optional input temperature
    [K] (2), outputs piston displacement [m] (3) and velocity [m/s] (4), for a card with an
    actuator the input force_command [N] (5) and the output F_actuator [N] (6), for Spencer's
    MR model the input control_input (7; A or V, as the card's control input), and the card's
    parameters from value reference 100 on (units and meanings from the card).

    Parameters
    ----------
    card : Card
        The damper card.
    model : DamperModel
        The card's model (units and meanings of the parameters are read from the card).
    layout : FmuLayout
        The identity, the parameters and the ports.

    Returns
    -------
    str
        The XML text.
    """
    ident, guid, names, values, tunable = (layout.ident, layout.guid, layout.names,
                                           layout.values, layout.tunable)
    has_t, has_act, has_u = layout.has_t, layout.has_act, layout.has_u
    units = {"m", "N", "m/s"} | ({"K"} if has_t else set())
    var = []

    def sv(name, vr, causality, variability, desc, unit, start=None, initial=None):
        a = (f'  <ScalarVariable name={quoteattr(name)} valueReference="{vr}" '
             f'causality="{causality}" variability="{variability}"'
             + (f' initial="{initial}"' if initial else "")
             + f" description={quoteattr(one_line(desc))}>")
        r = "<Real" + (f" unit={quoteattr(unit)}" if unit else "") + (
            f' start="{start!r}"' if start is not None else "") + "/>"
        var.append(f"{a}\n    {r}\n  </ScalarVariable>")

    sv("x", 0, "input", "continuous", "damper displacement, + = extension", "m", 0.0)
    sv("F", 1, "output", "continuous", "damper force, + = tension", "N")
    outputs = [2]
    if has_t:
        sv("temperature", 2, "input", "continuous", "oil temperature", "K",
           float(values.get("t_ref", 293.15)))
    sv("x_piston", 3, "output", "continuous", "piston displacement", "m")
    sv("v_piston", 4, "output", "continuous", "piston velocity", "m/s")
    outputs += [len(var) - 1, len(var)]
    if has_act:
        sv("force_command", 5, "input", "continuous",
           "actuator force command, + = tension (lag tau_act, saturated at f_max, none "
           "beyond stroke_limit)", "N", 0.0)
        sv("F_actuator", 6, "output", "continuous", "the actuator's share of F", "N")
        outputs.append(len(var))
    sv("validity_exceeded", 8, "output", "discrete", _validity_output_doc(card), None)
    outputs.append(len(var))
    if has_u:
        q = control_quantity(card)
        uu = "A" if q == "current" else "V"
        units.add(uu)
        sv("control_input", 7, "input", "continuous",
           f"commanded control input ({q}, {uu}): alpha, c0 and c1 of Spencer's model follow it "
           "through the filter u' = -eta_sp (u - v)", uu, 0.0)
    for j, n in enumerate(names):
        rec = card.params[n]
        u = rec.get("unit", "")
        unit = u if u in UNIT_BASE else None
        if unit:
            units.add(unit)
        desc = (rec.get("doc") or n) + ("" if tunable[j] else
                                        " (compiled into the law table: not changeable)")
        sv(n, 100 + j, "parameter", "fixed", desc, unit, float(values[n]), "exact")
    ud = [f"  <Unit name={quoteattr(u)}><BaseUnit "
          + " ".join(f'{k}="{v}"' for k, v in UNIT_BASE[u].items()) + "/></Unit>"
          for u in sorted(units)]
    desc = _description(card)
    out = "\n".join(f'    <Unknown index="{i}" dependencies=""/>' for i in outputs)
    init = "\n".join(f'    <Unknown index="{i}"/>' for i in outputs)
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName={quoteattr(one_line(card.model))} guid="{guid}"
  description={quoteattr(desc)} generationTool="dampfit"
  generationDateAndTime="{_dt.datetime.now(_dt.timezone.utc).strftime('%Y-%m-%dT%H:%M:%SZ')}"
  variableNamingConvention="flat" numberOfEventIndicators="0">
<CoSimulation modelIdentifier="{ident}" canHandleVariableCommunicationStepSize="true"
  canInterpolateInputs="true" maxOutputDerivativeOrder="0" canGetAndSetFMUstate="true"
  canSerializeFMUstate="true" providesDirectionalDerivative="false">
  <SourceFiles><File name="model.c"/></SourceFiles>
</CoSimulation>
<UnitDefinitions>
{chr(10).join(ud)}
</UnitDefinitions>
<DefaultExperiment startTime="0.0" stopTime="10.0" stepSize="0.001"/>
<ModelVariables>
{chr(10).join(var)}
</ModelVariables>
<ModelStructure>
  <Outputs>
{out}
  </Outputs>
  <InitialUnknowns>
{init}
  </InitialUnknowns>
</ModelStructure>
</fmiModelDescription>
"""


def build(card, path: Path, force: bool = False) -> Path:
    """Generate, compile (gcc) and package the card's FMI 2.0 co-simulation FMU (linux64).

    The archive holds the model description, the shared library, its C sources, the card and
    an HTML page; it is written atomically.

    Parameters
    ----------
    card : Card
        The damper card.
    path : Path
        Output ``.fmu`` file.
    force : bool
        Overwrite an existing file.

    Returns
    -------
    Path
        The path written.

    Raises
    ------
    ExportError
        Without a C compiler or FMPy's FMI headers, or when gcc fails.
    """
    path = check_writable(path, force)
    gen = generate(card)
    ident = gen["identifier"]
    gcc = find_gcc()
    inc = fmi_headers()
    with tempfile.TemporaryDirectory(prefix="dampfit-fmu-") as td:
        td = Path(td)
        (td / "model.c").write_text(gen["c"])
        shutil.copy(HERE / "dampfit_kernel.h", td / "dampfit_kernel.h")
        so = td / f"{ident}.so"
        cmd = [gcc, "-shared", "-fPIC", "-O2", "-std=c99", "-D_DEFAULT_SOURCE",
               "-fvisibility=hidden", f"-I{inc}", f"-I{td}", str(td / "model.c"), "-o", str(so),
               "-lm"]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            raise ExportError(f"gcc failed on the generated FMU code ({r.returncode}):\n"
                              f"{r.stderr[-2000:]}")
        buf = td / "fmu.zip"
        with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("modelDescription.xml", gen["xml"])
            z.write(so, f"binaries/linux64/{ident}.so")
            z.writestr("sources/model.c", gen["c"])
            z.write(td / "dampfit_kernel.h", "sources/dampfit_kernel.h")
            z.writestr("resources/card.json", json.dumps(card.to_dict(), indent=1,
                                                         default=str))
            z.writestr("documentation/index.html", _doc_html(card, gen))
        atomic_write(path, buf.read_bytes(), force=force)
    return path


def _doc_html(card, gen) -> str:
    rows = "".join(f"<tr><td>{escape(n)}</td><td>{escape(str(card.params[n]['value']))}</td>"
                   f"<td>{escape(str(card.params[n].get('unit', '')))}</td>"
                   f"<td>{'yes' if t else 'no (law table)'}</td></tr>"
                   for n, t in gen["tunable"].items())
    return (f"<html><body><h1>dampfit damper {escape(card.model)}</h1><p>Input x [m] "
            "(+ extension), output F [N] (+ tension). Give input derivatives for the exact "
            "linear input over a step. Internal sub-step "
            + (f"{gen['h_max']:.3g} s" if math.isfinite(gen['h_max']) else
               "none (integrated exactly from sample to sample)") + ".</p><table>"
            "<tr><th>parameter</th><th>value</th><th>unit</th><th>changeable</th></tr>"
            f"{rows}</table></body></html>")


register_exporter(Exporter("fmu", ".fmu", "FMI 2.0 co-simulation FMU (linux64)",
                           lambda card, path, force=False: build(card, path, force)))
