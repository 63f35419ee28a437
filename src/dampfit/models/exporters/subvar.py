"""Simpack subvar file (``.subvar``) for a series spring-damper force element.

Targets Simpack force element 86 (series spring-damper, 'FE 86 Spring-Damper Serial PtP');
its parameter numbering as published (8-13 series stiffness, 14-19 series damping, 20-25
parallel stiffness, 26-31 parallel damping) is quoted in the comments for orientation and not
relied on beyond that: the file only defines subvars, which the model's force element and an
input function reference by name:

    $_dampfit_k_series      series stiffness [N/m]  (k_t, k_c when asymmetric)
    $_dampfit_c_lin         linear damping below the knee [N s/m] (slope of the F-v law at 0)
    $_dampfit_fv_n          number of points of the F-v input function
    $_dampfit_fv_v_NNN      velocity of point NNN [m/s], ascending through 0
    $_dampfit_fv_f_NNN      force of point NNN [N], rebound (extension) positive
    $_dampfit_<param>       every card parameter, SI

The F-v input function (an input function of type 'spline' or 'linear' over x = velocity) takes
its x and y values from the ``fv_v`` / ``fv_f`` subvars; the force element's damping law is set
to that input function.  Load the file as an overriding subvar set.
"""
from __future__ import annotations

import numpy as np

from dampfit.common.output import atomic_write
from dampfit.models.exporters.registry import Exporter, register_exporter
from dampfit.models.exporters.helpers import fv_curve, one_line, series_stiffness, summary_lines

FIRST_LINE = "!file.version=3.5! Removing this line will make the file unreadable"


def _line(name: str, val: float, comment: str) -> str:
    return f"subvar.str (   $_{name}   ) = '{val:.10g}'   ! {one_line(comment, 160)}"


def text(card) -> str:
    """The card as a Simpack subvar file for a series spring-damper (force element 86).

    Series stiffness in tension and compression [N/m], the damping at zero velocity [N s/m],
    every card parameter, and the F-v input function as velocity [m/s] -> force [N] points.

    Parameters
    ----------
    card : Card
        The damper card.

    Returns
    -------
    str
        The file's ASCII text.
    """
    vel, force = fv_curve(card)
    out = [FIRST_LINE, "", "!" + "*" * 78]
    out += [f"! {n}" for n in summary_lines(card)]
    out += ["! target: Simpack FE 86 series spring-damper (params 8-13 series stiffness,",
            "!         14-19 series damping, 20-25 parallel stiffness, 26-31 parallel damping)",
            "!         with the damping law from the input function built from the fv_* subvars",
            "!" + "*" * 78, ""]
    kt, kc = series_stiffness(card)
    if kt is not None:
        out.append(_line("dampfit_k_series", kt, "series stiffness in tension [N/m]"))
        out.append(_line("dampfit_k_series_compression", kc,
                         "series stiffness in compression [N/m]"))
    i0 = int(np.argmin(np.abs(vel)))
    slope = (force[i0 + 1] - force[i0 - 1]) / (vel[i0 + 1] - vel[i0 - 1])
    out.append(_line("dampfit_c_lin", slope, "damping at zero velocity [N s/m]"))
    for name, rec in card.params.items():
        out.append(_line(f"dampfit_{name}", float(rec["value"]),
                         f"{name} [{rec.get('unit', '')}] {rec.get('doc', '')}"))
    out += ["", "! F-v input function: velocity [m/s] -> force [N]"]
    out.append(f"subvar.str (   $_dampfit_fv_n   ) = '{len(vel)}'   ! number of points")
    for k, (v, f) in enumerate(zip(vel, force), 1):
        out.append(_line(f"dampfit_fv_v_{k:03d}", v, f"velocity point {k} [m/s]"))
        out.append(_line(f"dampfit_fv_f_{k:03d}", f, f"force point {k} [N]"))
    return "\n".join(out) + "\n"


def write(card, path, force=False):
    """Write the ``.subvar`` file atomically.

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
    return atomic_write(path, text(card), force=force, encoding="ascii")


register_exporter(Exporter("subvar", ".subvar", "Simpack subvar file (series spring-damper)",
                           write))
