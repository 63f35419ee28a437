"""Helpers shared by the exporters: the card's curve, text sanitising, provenance lines."""
from __future__ import annotations

import re

import numpy as np


def fv_curve(card) -> tuple[np.ndarray, np.ndarray]:
    """The card's quasi-static F-v law as one ascending curve through (0, 0): velocities [m/s]
    from the largest compression to the largest rebound speed, forces [N] (rebound positive)."""
    if card.fv_table is None:
        card.characterise()
    t = card.fv_table
    v = np.asarray(t["velocity_m_per_s"], float)
    fr = np.asarray(t["force_rebound_n"], float)
    fc = np.asarray(t["force_compression_n"], float)
    vel = np.concatenate([-v[::-1], [0.0], v])
    force = np.concatenate([fc[::-1], [0.0], fr])
    return vel, force


def one_line(text, limit: int = 200) -> str:
    """Printable ASCII on one line (for comments in any format)."""
    s = re.sub(r"[^\x20-\x7e]", "?", str(text))
    return s[:limit]


def c_comment(text) -> str:
    """Text made safe inside a C block comment: printable ASCII on one line, no ``/*`` or ``*/``.

    Parameters
    ----------
    text : object
        Anything printable.

    Returns
    -------
    str
    """
    return one_line(text).replace("*/", "* /").replace("/*", "/ *")


def c_string(text) -> str:
    """A C string literal: every character that is not plainly safe is an octal escape."""
    out = []
    for ch in str(text).encode("utf-8"):
        c = chr(ch)
        out.append(c if (c.isalnum() or c in " _.,:;-+=()[]/") else f"\\{ch:03o}")
    return '"' + "".join(out) + '"'


def value(card, name: str, default: float = 0.0) -> float:
    """A parameter's value from a card, or a default when the card lacks it.

    Parameters
    ----------
    card : Card
        The damper card.
    name : str
        Parameter name.
    default : float
        Value when ``name`` is not among the card's parameters.

    Returns
    -------
    float
        The value in SI units.
    """
    rec = card.params.get(name)
    return float(rec["value"]) if rec else default


def series_stiffness(card) -> tuple[float | None, float | None]:
    """(tension, compression) series stiffness [N/m], None for a rigid dashpot."""
    if "k_s" in card.params:
        k = value(card, "k_s")
        return k, k
    if "k_t" in card.params:
        return value(card, "k_t"), value(card, "k_c")
    return None, None


def summary_lines(card, whole_model: bool = False) -> list[str]:
    """Plain-language lines about what the card holds beyond the F-v curve.  ``whole_model``:
    the export is the card's whole model (Modelica, FMU), not a curve, and the lines say that
    each part is in it instead of how to add it around the curve."""
    from dampfit.models.validity import describe

    lines = [f"dampfit damper card: model {one_line(card.model)}"]
    env = describe(getattr(card, "validity", None))
    if env:
        lines.append(env)
    if getattr(card, "kstar_grid", None) and not whole_model:
        lines.append(f"measured complex-stiffness grid ({len(card.kstar_grid)} tests): this "
                     "format has no amplitude- and frequency-dependent table that dampfit "
                     "writes; it is in the csv export (kstar_grid.csv) and the JSON card")
    prov = card.provenance or {}
    if prov.get("tool_version"):
        lines.append(f"written by dampfit {one_line(prov['tool_version'])}, "
                     f"{one_line(prov.get('created', ''))}")
    kt, kc = series_stiffness(card)
    if kt is not None:
        where = ("in series with the dashpot in this model" if whole_model else
                 "the damper is a spring in series with this curve; model it as a "
                 "spring/bushing in series")
        if kt == kc:
            lines.append(f"SERIES STIFFNESS k_s = {kt:.6g} N/m ({kt / 1e3:.6g} N/mm): {where}")
        else:
            lines.append(f"SERIES STIFFNESS k_t = {kt:.6g} N/m in tension, k_c = {kc:.6g} N/m in "
                         f"compression: {where}")
    for name, what in (("t_open", "FSD by-pass: opens t_open s after a reversal"),
                       ("x_h", "position by-pass: opens beyond |x| > x_h")):
        if name in card.params:
            lines.append(f"{what} ({name} = {value(card, name):.6g})" + (
                "; in this model" if whole_model else
                "; the curve is the closed-valve law and cannot hold the valve"))
    in_curve = {"f_c", "f_c_rebound", "f_c_compression", "v_eps"}  # the F-v table holds them
    for name, unit, what in (("f_c", "N", "seal friction"),
                             ("f_c_rebound", "N", "dry friction in rebound"),
                             ("f_c_compression", "N", "dry friction in compression"),
                             ("v_eps", "m/s", "friction transition velocity"),
                             ("k_gas", "N/m", "gas stiffness"),
                             ("f_gas", "N", "gas preload"), ("play", "m", "free play"),
                             ("m_int", "kg", "internal mass"), ("kappa", "1/K", "thermal fade"),
                             ("tau_lag", "s", "main-valve lag")):
        if name in card.params:
            lines.append(f"{what} {name} = {value(card, name):.6g} {unit}"
                         + (" (in this model)" if whole_model else
                            " (included in the curve)" if name in in_curve else
                            " (not in the curve)"))
    if "k_bw" in card.params:
        lines.append("Bouc-Wen hysteresis (pre-yield branch): " + (
            "in this model" if whole_model else
            "the curve holds only its yield force (1 - alpha_bw) k_bw z_y, z_y = 1 / (beta_bw "
            "(1 + gamma_ratio_bw)) for n_bw = 1, not the pre-yield loop"))
    ctl = getattr(card, "control", None)
    if ctl:
        ref = (prov.get("control_reference") or {})
        at = f" at {ref['value']:.4g} {ref.get('unit', '')}" if "value" in ref else ""
        lines.append(f"CONTROL INPUT: the card's parameters follow the {one_line(ctl.get('input'))} "
                     f"({', '.join(map(one_line, ctl.get('params', {})))}); this export is one "
                     f"operating point{at} (dampfit simulate CARD --control VALUE for another)")
    return [one_line(x, 300) for x in lines]


def control_quantity(card) -> str:
    """The control input a card's model follows: ``"current"`` or ``"voltage"``, from its
    control section, else from the provenance of a joint fit (``control_input``), else
    ``"current"``.

    Parameters
    ----------
    card : Card
        The damper card.
    """
    q = (getattr(card, "control", None) or {}).get("input")
    if not q:
        q = ((getattr(card, "provenance", None) or {}).get("control_input") or {}).get("quantity")
    return q if q in ("current", "voltage") else "current"
