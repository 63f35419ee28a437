"""Modelica model (``.mo``) of a card: a series spring (k_t / k_c, free play) and a dashpot whose
law is the card's piecewise-linear table (the kernel's own table: exact for linear and bilinear
laws, finely tabulated for curved ones), with seal friction, gas spring, internal mass, thermal
fade (temperature input) and the by-pass valve logic where the card has them.

The model extends ``Modelica.Mechanics.Translational.Interfaces.PartialCompliant`` (flanges
flange_a, flange_b; ``f`` is the force between them, positive in tension, s_rel the length).
Equations (x = s_rel - s_rel0 the damper displacement, x_d the piston):

    f = s(x - x_d)                                        series spring (k_t, k_c, play)
    m der(v_d) = s(x - x_d) - sigma f_law(v_d) - f_c(v_d) v_d / sqrt(v_d^2 + v_eps^2) - k_gas x_d - f_gas
    (f_c(v_d): the rebound level for v_d >= 0, the compression level below; with a
    transition velocity the regularised f_c(v_d) max(-1, min(1, v_d / v_eps)) instead)
    (the smooth sigmoid: dampfit's kernel and FMU interpolate it at 25 points, within 0.1 % of
    f_c, to stay exactly integrable)
    (m = 0: the algebraic balance), der(x_d) = v_d
    sigma = fade(T) * (1 - s_f (1 - r_f)) * (1 - s_p (1 - r_p))

FSD valve: the reservoir empties during (time - t_rev) / t_open after the last reversal
(the velocity reaching zero after passing v_rev, or crossing zero before it did), the
opening s_f relaxes towards 1 once it is empty, towards 0 before (time constant tau_valve).
Position valve: s_p = smoothstep((|x_d| - x_h) / x_w + 1/2).
Bouc-Wen hysteresis (rigid cards): f gains bw_k (bw_alpha x + (1 - bw_alpha) bw_z) with
der(bw_z) = bw_A v - bw_beta |v| |bw_z|^bw_n sign(bw_z) - bw_gamma v |bw_z|^bw_n, v = der(x).
LuGre through a free play (rigid cards): f gains lg_sigma0 lg_z with, in contact,
der(lg_z) = v - lg_sigma0 |v| lg_z / lg_g(v); the contact opens where lg_z reaches zero and closes
when the rod has crossed the gap 2 lg_play (when-equations, reinit).
"""
from __future__ import annotations

from dataclasses import astuple, dataclass

import math

import re

from dampfit.common.output import atomic_write
from dampfit.models import layout as K
from dampfit.models.exporters.registry import Exporter, register_exporter
from dampfit.models.exporters.helpers import control_quantity, one_line, summary_lines

UNITS = {"N s/m": "N.s/m", "-": "1", "": "1", "1/m^n": ""}  # beta, gamma: 1/m^n, n a parameter


def _ident(name: str) -> str:
    s = re.sub(r"\W", "_", name)
    return s if s and not s[0].isdigit() else f"M_{s}"


def _str(text: str) -> str:
    return '"' + one_line(text).replace("\\", "/").replace('"', "'") + '"'


def _vec(a) -> str:
    items = [f"{float(x):.17g}" for x in a]
    rows = [", ".join(items[i:i + 6]) for i in range(0, len(items), 6)]
    return "{" + ",\n      ".join(rows) + "}"


def _slope_at_zero(vp, fp, s_lo, s_hi, side: int) -> float:
    """The law table's slope just above (side 1) or below (side -1) v = 0."""
    vp = list(map(float, vp))
    fp = list(map(float, fp))
    if side > 0:
        if 0.0 >= vp[-1]:
            return float(s_hi)
        i = next(i for i, v in enumerate(vp) if v > 0.0)
        if i == 0:
            return float(s_lo)
        return (fp[i] - fp[i - 1]) / (vp[i] - vp[i - 1])
    if 0.0 <= vp[0]:
        return float(s_lo)
    i = max(i for i, v in enumerate(vp) if v < 0.0)
    if i == len(vp) - 1:
        return float(s_hi)
    return (fp[i + 1] - fp[i]) / (vp[i + 1] - vp[i])


def _kstar_grid_tables(card) -> list[str]:
    """The card's measured complex-stiffness grid as two parameter matrices in the layout of
    ``Modelica.Blocks.Tables.CombiTable2Ds`` (the Modelica Standard Library's: the first
    column the u1 grid, here the amplitude [m]; the first row the u2 grid, the frequency [Hz];
    the rest the values, storage and loss stiffness [N/m]), for a table block the user
    connects; not used by the model's own equations.  A grid that is not rectangular is said
    and left to the CSV export."""
    from dampfit.models.kstargrid import rectangular

    grid = getattr(card, "kstar_grid", None)
    if not grid:
        return []
    rect = rectangular(grid)
    if rect is None:
        return ["  // measured complex-stiffness grid: not a full amplitude x frequency table "
                "(see the csv export's kstar_grid.csv)"]
    amps, freqs, storage, loss = rect
    out = ["  // measured complex-stiffness grid (first harmonic of the measured loops), in the "
           "layout of Modelica.Blocks.Tables.CombiTable2Ds: u1 = amplitude [m] (first column), "
           "u2 = frequency [Hz] (first row); not used by the equations below"]
    for name, vals, what in (("kstar_storage_table", storage, "storage stiffness K' [N/m]"),
                             ("kstar_loss_table", loss, "loss stiffness K'' [N/m]")):
        rows = ["0, " + ", ".join(f"{f:.9g}" for f in freqs)]
        rows += [f"{a:.9g}, " + ", ".join(f"{v:.9g}" for v in row) for a, row in zip(amps, vals)]
        out.append(f"  parameter Real {name}[{len(amps) + 1}, {len(freqs) + 1}] = [" +
                   "; ".join(rows) + f"] {_str('measured ' + what)};")
    return out


def _functions(lag: bool) -> list[str]:
    """The model's protected functions: the law table's piecewise-linear interpolation and,
    for a lagging main valve, its inverse."""
    L = []
    L.append("protected")
    L.append("  function pwl \"piecewise-linear law with linear extrapolation\"")
    L.append("    input Real v; input Real vp[:]; input Real fp[:]; input Real s_lo; input Real s_hi;")
    L.append("    output Real f;")
    L.append("  protected")
    L.append("    Integer lo; Integer hi; Integer mid; Integer n = size(vp, 1);")
    L.append("  algorithm")
    L.append("    if v <= vp[1] then")
    L.append("      f := fp[1] + s_lo * (v - vp[1]);")
    L.append("    elseif v >= vp[n] then")
    L.append("      f := fp[n] + s_hi * (v - vp[n]);")
    L.append("    else")
    L.append("      lo := 1; hi := n;")
    L.append("      while hi - lo > 1 loop")
    L.append("        mid := div(lo + hi, 2);")
    L.append("        if vp[mid] <= v then lo := mid; else hi := mid; end if;")
    L.append("      end while;")
    L.append("      f := fp[lo] + (fp[hi] - fp[lo]) / (vp[hi] - vp[lo]) * (v - vp[lo]);")
    L.append("    end if;")
    L.append("  end pwl;")
    if lag:
        L.append("  function pwl_inv \"inverse of the monotone law table\"")
        L.append("    input Real f; input Real vp[:]; input Real fp[:]; input Real s_lo; "
                 "input Real s_hi;")
        L.append("    output Real v;")
        L.append("  protected")
        L.append("    Integer lo; Integer hi; Integer mid; Integer n = size(vp, 1);")
        L.append("  algorithm")
        L.append("    if f <= fp[1] then")
        L.append("      v := vp[1] + (f - fp[1]) / s_lo;")
        L.append("    elseif f >= fp[n] then")
        L.append("      v := vp[n] + (f - fp[n]) / s_hi;")
        L.append("    else")
        L.append("      lo := 1; hi := n;")
        L.append("      while hi - lo > 1 loop")
        L.append("        mid := div(lo + hi, 2);")
        L.append("        if fp[mid] <= f then lo := mid; else hi := mid; end if;")
        L.append("      end while;")
        L.append("      v := vp[lo] + (vp[hi] - vp[lo]) / (fp[hi] - fp[lo]) * (f - fp[lo]);")
        L.append("    end if;")
        L.append("  end pwl_inv;")
    return L


@dataclass(frozen=True)
class _Parts:
    """What of the card's model the text holds: a rigid element (no series spring), oil
    temperature, the FSD and position valves, the main valve's lag, Bouc-Wen, Spencer (with
    its control input), LuGre through its play."""

    rigid: bool
    thermal: bool
    fsd: bool
    pos: bool
    lag: bool
    bw: bool
    spn: bool
    spu: bool
    lg: bool

    @classmethod
    def of(cls, model, spec) -> _Parts:
        """The parts of a compiled model (its kernel parameter vector says which are on).

        Parameters
        ----------
        model : DamperModel
        spec : KernelSpec
        """
        p = spec.p
        spn = p[K.P_SP] > 0
        # Spencer's control input: only when its coefficients follow it (a one-point card
        # has no input to connect)
        spu = spn and any(p[i] != 0.0 for i in (K.P_SPALB, K.P_SPC0B, K.P_SPC1B, K.P_SPETA))
        return cls(rigid=spec.rigid, thermal=p[K.P_KAPPA] != 0 or model.has("thermal_fade"),
                   fsd=p[K.P_FSD] > 0, pos=p[K.P_POS] > 0, lag=p[K.P_TAUL] > 0,
                   bw=p[K.P_BW] > 0, spn=spn, spu=spu, lg=p[K.P_LG] > 0)


def _variables(parts: _Parts) -> list[str]:
    """The model's variables (beside PartialCompliant's s_rel and f): the displacement, the
    piston, the law's force and scale, and the states of the parts the card has."""
    rigid, _thermal, fsd, pos, lag, bw, spn, spu, lg = astuple(parts)
    L = []
    L.append("  Real x(unit = \"m\") \"damper displacement (+ extension)\";")
    L.append("  Real scale(unit = \"1\") \"valve and temperature factor on the law\";")
    if not rigid:
        L.append("  Real x_d(unit = \"m\", start = 0) \"piston displacement\";")
        L.append("  Real v_d(unit = \"m/s\", start = 0) \"piston velocity\";")
    else:
        L.append("  Real v_d(unit = \"m/s\") \"piston velocity (= der(x))\";")
    L.append("  Real f_damp(unit = \"N\") \"dashpot + friction force at the piston\";")
    if bw:
        L.append("  Real bw_z(unit = \"m\", start = 0, fixed = true) \"Bouc-Wen hysteretic "
                 "displacement\";")
    if lg:
        L.append("  Real lg_z(unit = \"m\", start = 0, fixed = true) \"LuGre: bristle "
                 "deflection\";")
        L.append("  Real lg_e(unit = \"m\", start = 0, fixed = true) \"LuGre: rod over slider, "
                 "within +-lg_play\";")
        L.append("  discrete Real lg_side(start = 0, fixed = true) \"LuGre: side in contact "
                 "(+1, -1; 0 in the gap)\";")
        L.append("  Real lg_g(unit = \"N\") \"LuGre: Stribeck level\";")
    if spn:
        L.append("  Real sp_w(unit = \"m\", start = 0, fixed = true) \"Spencer: x - y, the "
                 "rod's travel over the internal point\";")
        L.append("  Real sp_wd(unit = \"m/s\") \"der(sp_w)\";")
        L.append("  Real sp_z(unit = \"m\", start = 0, fixed = true) \"Spencer: hysteretic "
                 "variable\";")
    if spu:
        L.append("  Real sp_u \"Spencer: the filtered control input\";")
        L.append("  Real sp_al(unit = \"N/m\") \"Spencer: alpha at the filtered input\";")
        L.append("  Real sp_c0u(unit = \"N.s/m\") \"Spencer: c0 at the filtered input\";")
        L.append("  Real sp_c1u(unit = \"N.s/m\") \"Spencer: c1 at the filtered input\";")
    if fsd:
        L.append("  discrete Real fsd_dir(start = 0, fixed = true) \"last direction\";")
        L.append("  discrete Real fsd_t_rev(unit = \"s\", start = 0, fixed = true) \"last reversal\";")
        L.append("  Real fsd_q(unit = \"1\") \"reservoir fraction emptied\";")
        L.append("  Real fsd_s(unit = \"1\", start = 0, fixed = true) \"FSD valve opening\";")
    if lag:
        L.append("  Real c_lag(unit = \"N.s/m\", start = lag_c0_rebound, fixed = true) "
                 "\"coefficient of the lagging main valve\";")
        L.append("  Real f_valve(unit = \"N\") \"force the main valve carries (law level)\";")
        L.append("  Real v_set(unit = \"m/s\") \"speed at which the law gives f_valve\";")
    if pos:
        L.append("  Real pos_u(unit = \"1\");")
        L.append("  Real pos_s(unit = \"1\") \"position valve opening\";")
    return L


def _fsd_equations() -> list[str]:
    """The FSD valve's events and state, as kernel._fsd_direction: the stroke's sign, 1 once
    armed (its speed passed v_rev), 0.5 before; an armed stroke reverses when its speed
    reaches zero, one not yet armed when its speed crosses zero; the first stroke from rest
    starts at v_rev."""
    return ["  when abs(pre(fsd_dir)) < 0.25 and v_d > fsd_v_rev then",
            "    fsd_dir = 1;",
            "    fsd_t_rev = time;",
            "  elsewhen abs(pre(fsd_dir)) < 0.25 and v_d < -fsd_v_rev then",
            "    fsd_dir = -1;",
            "    fsd_t_rev = time;",
            "  elsewhen pre(fsd_dir) > 0.75 and v_d <= 1e-3 * fsd_v_rev then",
            "    fsd_dir = -0.5;",
            "    fsd_t_rev = time;",
            "  elsewhen pre(fsd_dir) < -0.75 and v_d >= -1e-3 * fsd_v_rev then",
            "    fsd_dir = 0.5;",
            "    fsd_t_rev = time;",
            "  elsewhen pre(fsd_dir) > 0.25 and pre(fsd_dir) < 0.75 and v_d < -1e-3 * fsd_v_rev "
            "then",
            "    fsd_dir = -0.5;",
            "    fsd_t_rev = time;",
            "  elsewhen pre(fsd_dir) < -0.25 and pre(fsd_dir) > -0.75 and v_d > 1e-3 * fsd_v_rev "
            "then",
            "    fsd_dir = 0.5;",
            "    fsd_t_rev = time;",
            "  elsewhen pre(fsd_dir) > 0.25 and pre(fsd_dir) < 0.75 and v_d > fsd_v_rev then",
            "    fsd_dir = 1;",
            "  elsewhen pre(fsd_dir) < -0.25 and pre(fsd_dir) > -0.75 and v_d < -fsd_v_rev "
            "then",
            "    fsd_dir = -1;",
            "  end when;",
            "  fsd_q = if fsd_dir == 0 then 0 else (time - fsd_t_rev) / fsd_t_open;",
            "  der(fsd_s) = ((if fsd_q >= 1 then 1 else 0) - fsd_s) / fsd_tau;"]


def _rigid_equations(p, parts: _Parts) -> list[str]:
    """The force of a rigid model (no series spring): the dashpot's with the parallel
    spring, and the Bouc-Wen, LuGre or Spencer element's own state and force."""
    bw, spn, spu, lg = parts.bw, parts.spn, parts.spu, parts.lg
    if bw:
        return ["  der(bw_z) = bw_A * v_d - bw_beta * abs(v_d) * abs(bw_z) ^ bw_n * sign(bw_z)"
                " - bw_gamma * v_d * abs(bw_z) ^ bw_n;",
                "  f = f_damp + k_parallel * x + f_parallel"
                " + bw_k * (bw_alpha * x + (1 - bw_alpha) * bw_z);"]
    if lg:
        # kernel.lg_advance: the slider moves with the rod while in contact; the contact
        # opens where the bristles' force reaches zero, and closes across the gap 2 lg_play
        return [("  lg_g = if v_d >= 0 then lg_fc + (lg_fs - lg_fc) * exp(-(v_d / lg_vs) ^ 2)"
                 " else lg_fc_c + (lg_fs_c - lg_fc_c) * exp(-(v_d / lg_vs) ^ 2);")
                if p[K.P_LGAS] > 0 else
                "  lg_g = lg_fc + (lg_fs - lg_fc) * exp(-(v_d / lg_vs) ^ 2);",
                "  der(lg_z) = if lg_side <> 0 then v_d - lg_sigma0 * abs(v_d) * lg_z / lg_g"
                " else 0;",
                "  der(lg_e) = if lg_side == 0 then v_d else 0;",
                "  when pre(lg_side) == 0 and lg_e > lg_play then",
                "    lg_side = 1;",
                "    reinit(lg_e, lg_play);",
                "  elsewhen pre(lg_side) == 0 and lg_e < -lg_play then",
                "    lg_side = -1;",
                "    reinit(lg_e, -lg_play);",
                "  elsewhen pre(lg_side) > 0 and lg_z < 0 then",
                "    lg_side = 0;",
                "    reinit(lg_z, 0);",
                "  elsewhen pre(lg_side) < 0 and lg_z > 0 then",
                "    lg_side = 0;",
                "    reinit(lg_z, 0);",
                "  end when;",
                "  f = f_damp + k_parallel * x + f_parallel + lg_sigma0 * lg_z;"]
    if spu:
        return ["  if sp_eta > 0 then",
                "    der(sp_u) = -sp_eta * (sp_u - u_cmd);",
                "  else",
                "    sp_u = u_cmd;",
                "  end if;",
                "  sp_al = max(sp_alpha + sp_alpha_b * sp_u, 0);",
                "  sp_c0u = max(sp_c0 + sp_c0_b * sp_u, 0);",
                "  sp_c1u = max(sp_c1 + sp_c1_b * sp_u, 1);",
                "  sp_wd = (sp_c1u * v_d - sp_al * sp_z - sp_k0 * sp_w) / (sp_c0u + sp_c1u);",
                "  der(sp_w) = sp_wd;",
                "  der(sp_z) = -sp_gamma * abs(sp_wd) * sp_z * abs(sp_z) ^ (sp_n - 1)"
                " - sp_beta * sp_wd * abs(sp_z) ^ sp_n + sp_A * sp_wd;",
                "  f = f_damp + k_parallel * x + f_parallel + sp_c1u * (v_d - sp_wd);"]
    if spn:
        return ["  sp_wd = (sp_c1 * v_d - sp_alpha * sp_z - sp_k0 * sp_w) / (sp_c0 + sp_c1);",
                "  der(sp_w) = sp_wd;",
                "  der(sp_z) = -sp_gamma * abs(sp_wd) * sp_z * abs(sp_z) ^ (sp_n - 1)"
                " - sp_beta * sp_wd * abs(sp_z) ^ sp_n + sp_A * sp_wd;",
                "  f = f_damp + k_parallel * x + f_parallel + sp_c1 * (v_d - sp_wd);"]
    return ["  f = f_damp + k_parallel * x + f_parallel;"]


def _equations(p, parts: _Parts) -> list[str]:
    """The model's equations: the displacement, the law's scale (temperature and valves),
    the dashpot's force, and the series spring (or the rigid element's own: Bouc-Wen,
    Spencer) to the force between the flanges; ``p`` the kernel's parameter vector."""
    rigid, thermal, fsd, pos, lag = parts.rigid, parts.thermal, parts.fsd, parts.pos, parts.lag
    L = []
    L.append("equation")
    L.append("  x = s_rel - s_rel0;")
    sc = ["1"]
    if thermal:
        sc.append("max(1 - fade_kappa * (T_oil - fade_t_ref), 0.05)")
    if fsd:
        sc.append("(1 - fsd_s * (1 - fsd_ratio))")
        L += _fsd_equations()
    if pos:
        xd = "x" if rigid else "x_d"
        sc.append("(1 - pos_s * (1 - pos_ratio))")
        L += [f"  pos_u = (abs({xd}) - pos_x_h) / pos_x_w + 0.5;",
              "  pos_s = if pos_u <= 0 then 0 else if pos_u >= 1 then 1 else "
              "pos_u * pos_u * (3 - 2 * pos_u);"]
    L.append(f"  scale = {' * '.join(sc)};")
    if lag:  # the valve answers the force it carries: tau c' = c_F(c v) - c
        L += ["  f_valve = c_lag * v_d;",
              "  v_set = pwl_inv(f_valve, law_v, law_f, law_slope_below, law_slope_above);",
              "  der(c_lag) = ((if abs(v_set) < 1e-9 then (if f_valve >= 0 then lag_c0_rebound"
              " else lag_c0_compression) else f_valve / v_set) - c_lag) / lag_tau;"]
    law_term = ("c_lag * v_d" if lag else
                "pwl(v_d, law_v, law_f, law_slope_below, law_slope_above)")
    L.append(f"  f_damp = scale * {law_term}"
             " + (if v_d >= 0 then f_coulomb else f_coulomb_compression) * "
             + ("max(-1, min(1, v_d / v_eps));" if p[K.P_FRAMP] > 0 else
                "v_d / sqrt(v_d * v_d + v_eps * v_eps);"))
    if rigid:
        L += ["  v_d = der(x);"]
        L += _rigid_equations(p, parts)
    else:
        L += ["  der(x_d) = v_d;",
              "  f = if x - x_d > play_half then k_tension * (x - x_d - play_half) else if "
              "x - x_d < -play_half then k_compression * (x - x_d + play_half) else 0;"]
        if p[K.P_MASS] > 0:
            L.append("  m_piston * der(v_d) = f - f_damp - k_parallel * x_d - f_parallel;")
        else:
            L.append("  0 = f - f_damp - k_parallel * x_d - f_parallel;")
    return L


def _element_parameters(card, p, parts: _Parts, law, par, L: list[str]) -> None:
    """Declare the kernel values of the valves, friction elements, MR elements and the
    thermal fade (through ``par``, which skips what the card declares), and their inputs
    (appended to ``L``); ``law`` the table (vp, fp, s_lo, s_hi)."""
    vp, fp, s_lo, s_hi = law
    fsd, pos, lag, bw, spn, spu, lg = (parts.fsd, parts.pos, parts.lag, parts.bw, parts.spn,
                                       parts.spu, parts.lg)
    thermal = parts.thermal
    if fsd:
        par("fsd_t_open", p[K.P_TOPEN], "s", "FSD reservoir time after a reversal")
        par("fsd_ratio", p[K.P_FSDR], "1", "force ratio with the FSD valve open")
        par("fsd_tau", p[K.P_TAUV], "s", "FSD valve time constant")
        par("fsd_v_rev", p[K.P_VREV], "m/s", "reversal detection threshold")
    if pos:
        par("pos_x_h", p[K.P_XH], "m", "position by-pass threshold")
        par("pos_ratio", p[K.P_POSR], "1", "force ratio with the position valve open")
        par("pos_x_w", p[K.P_XW], "m", "position valve transition width")
    if lag:
        par("lag_tau", p[K.P_TAUL], "s", "main-valve time constant")
        par("lag_c0_rebound", _slope_at_zero(vp, fp, s_lo, s_hi, 1), "N.s/m",
            "law slope at v = 0+ (valve closed)")
        par("lag_c0_compression", _slope_at_zero(vp, fp, s_lo, s_hi, -1), "N.s/m",
            "law slope at v = 0- (valve closed)")
    if bw:
        par("bw_k", p[K.P_BWK], "N/m", "Bouc-Wen pre-yield stiffness")
        par("bw_alpha", p[K.P_BWAL], "1", "Bouc-Wen elastic share")
        par("bw_A", p[K.P_BWA], "1", "Bouc-Wen A")
        par("bw_beta", p[K.P_BWB], "", "Bouc-Wen beta (1/m^bw_n)")
        par("bw_gamma", p[K.P_BWG] * p[K.P_BWB], "", "Bouc-Wen gamma (1/m^bw_n)")
        par("bw_n", p[K.P_BWN], "1", "Bouc-Wen exponent")
    if lg:
        par("lg_sigma0", p[K.P_LGS0], "N/m", "LuGre: bristle stiffness")
        par("lg_fc", p[K.P_LGFC], "N", "LuGre: Coulomb level")
        par("lg_fs", p[K.P_LGFS], "N", "LuGre: breakaway level")
        par("lg_vs", p[K.P_LGVS], "m/s", "LuGre: Stribeck velocity")
        par("lg_play", p[K.P_LGB], "m", "LuGre: free play (half-width) between rod and slider")
        if p[K.P_LGAS] > 0:
            par("lg_fc_c", p[K.P_LGFCC], "N", "LuGre: Coulomb level in compression")
            par("lg_fs_c", p[K.P_LGFSC], "N", "LuGre: breakaway level in compression")
    if spn:
        par("sp_alpha", p[K.P_SPAL], "N/m", "Spencer: Bouc-Wen stiffness on z")
        par("sp_c0", p[K.P_SPC0], "N.s/m", "Spencer: damping at large velocities")
        par("sp_k0", p[K.P_SPK0], "N/m", "Spencer: stiffness at large velocities")
        par("sp_c1", p[K.P_SPC1], "N.s/m", "Spencer: roll-off dashpot")
        par("sp_A", p[K.P_SPA], "1", "Spencer: Bouc-Wen A")
        par("sp_gamma", p[K.P_SPG], "", "Spencer: gamma, the |w'| term (1/m^sp_n)")
        par("sp_beta", p[K.P_SPBR] * p[K.P_SPG], "", "Spencer: beta, the w' term (1/m^sp_n)")
        par("sp_n", p[K.P_SPN], "1", "Spencer: Bouc-Wen exponent")
    if spu:
        q = control_quantity(card)
        uu = "A" if q == "current" else "V"
        par("sp_alpha_b", p[K.P_SPALB], f"N/(m.{uu})", "Spencer: slope of sp_alpha on the input")
        par("sp_c0_b", p[K.P_SPC0B], f"N.s/(m.{uu})", "Spencer: slope of sp_c0 on the input")
        par("sp_c1_b", p[K.P_SPC1B], f"N.s/(m.{uu})", "Spencer: slope of sp_c1 on the input")
        par("sp_eta", p[K.P_SPETA], "1/s", "Spencer: input filter rate (0: none)")
        L.append(f"  Modelica.Blocks.Interfaces.RealInput u_cmd(unit = \"{uu}\") \"commanded "
                 f"control input ({q})\";")
    if thermal:
        par("fade_kappa", p[K.P_KAPPA], "1/K", "loss of damping per kelvin")
        par("fade_t_ref", p[K.P_TREF], "K", "reference temperature")
        L.append("  Modelica.Blocks.Interfaces.RealInput T_oil(unit = \"K\") \"oil temperature\";")


def text(card, name: str | None = None) -> str:
    """The card as a Modelica model of the whole damper.

    Series spring (with free play), the dashpot law as its table (or Spencer's MR model as
    its equations), friction, gas spring and the
    valve states, in SI units; input the displacement x [m], output the force F [N].

    Parameters
    ----------
    card : Card
        The damper card.
    name : str, optional
        Model name in the file (from the file name when written).

    Returns
    -------
    str
        The ``.mo`` text.
    """
    model, values = card.build()
    spec = model.compile(values)
    p = spec.p
    lp = spec.law_params
    n = int(lp[0])
    vp, fp = lp[1:1 + n], lp[1 + n:1 + 2 * n]
    s_lo, s_hi = lp[1 + 2 * n], lp[2 + 2 * n]
    mname = _ident(name or ("Damper_" + card.model))
    parts = _Parts.of(model, spec)
    rigid, lag, spu = parts.rigid, parts.lag, parts.spu
    L = [f"model {mname} {_str('dampfit card ' + card.model + ' (generated by dampfit)')}"]
    L += [f"  // {one_line(x, 300)}" for x in summary_lines(card, whole_model=True)]
    L.append("  extends Modelica.Mechanics.Translational.Interfaces.PartialCompliant;")
    L.append("  // card parameters (SI)")
    for pname, rec in card.params.items():
        unit = UNITS.get(rec.get("unit", ""), rec.get("unit", ""))
        L.append(f"  parameter Real {_ident(pname)}(unit = {_str(unit)}) = "
                 f"{float(rec['value']):.17g} {_str(rec.get('doc', pname))};")
    L += _kstar_grid_tables(card)
    L.append("  // kernel values derived from them (equal to the card's)")
    declared = {_ident(n): float(r["value"]) for n, r in card.params.items()}

    def par(nm, val, unit, doc):
        if nm in declared:  # a card parameter of that name (friction_transition's v_eps)
            if not math.isclose(declared[nm], float(val), rel_tol=1e-12, abs_tol=1e-300):
                raise ValueError(f"Modelica export: kernel value {nm} = {float(val):.17g} "
                                 f"differs from the card parameter {nm} = {declared[nm]:.17g}")
            return  # the card's declaration serves
        declared[nm] = float(val)
        L.append(f"  parameter Real {nm}(unit = {_str(unit)}) = {float(val):.17g} {_str(doc)};")
    par("k_tension", p[K.P_KT], "N/m", "series stiffness in tension")
    par("k_compression", p[K.P_KC], "N/m", "series stiffness in compression")
    par("play_half", p[K.P_PLAY], "m", "free play (half-width)")
    par("m_piston", p[K.P_MASS], "kg", "internal (piston) mass")
    par("k_parallel", p[K.P_KPAR], "N/m", "parallel (gas) stiffness")
    par("f_parallel", p[K.P_FPAR], "N", "parallel (gas) preload")
    par("f_coulomb", p[K.P_FC], "N", "dry friction in rebound (v_d > 0)")
    par("f_coulomb_compression", p[K.P_FCC], "N", "dry friction in compression (v_d < 0)")
    par("v_eps", p[K.P_VEPS], "m/s", "friction smoothing velocity")
    par("s_rel0", 0.0, "m", "length at which the damper displacement x is zero")
    L.append(f"  parameter Real law_v[:](each unit = \"m/s\") = {_vec(vp)} \"law table: velocity\";")
    L.append(f"  parameter Real law_f[:](each unit = \"N\") = {_vec(fp)} \"law table: force\";")
    par("law_slope_below", s_lo, "N.s/m", "law slope below the table")
    par("law_slope_above", s_hi, "N.s/m", "law slope above the table")
    _element_parameters(card, p, parts, (vp, fp, s_lo, s_hi), par, L)
    L += _variables(parts)
    L += _functions(lag)
    if not rigid:  # start at rest in static equilibrium (as dampfit simulate does)
        L.append("initial equation")
        L.append("  v_d = 0;")
        if p[K.P_MASS] > 0:
            L.append("  der(v_d) = 0;")
    if spu:  # the filter at rest: the filtered input is the command
        L += ["initial equation", "  if sp_eta > 0 then", "    sp_u = u_cmd;", "  end if;"]
    L += _equations(p, parts)
    L.append(f"end {mname};")
    return "\n".join(L) + "\n"


def write(card, path, force=False):
    """Write the ``.mo`` file atomically, the model named after the file's stem.

    Parameters
    ----------
    card : Card
        The damper card.
    path : Path
        Output file.
    force : bool
        Overwrite an existing file.

    Returns
    -------
    Path
        The path written.
    """
    return atomic_write(path, text(card, name=path.stem), force=force, encoding="utf-8")


register_exporter(Exporter("modelica", ".mo", "Modelica model of the whole card (series spring, "
                           "law table, friction, play, gas, valves)", write))
