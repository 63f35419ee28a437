"""Adams/Car and VI-Rail damper property file ``.dpr`` (TeimOrbit format).

Blocks ``[MDI_HEADER]`` (FILE_TYPE 'dpr', FILE_VERSION 4.0, FILE_FORMAT 'ASCII'), ``[UNITS]``
(mm, newton, kg, second, degrees) and ``[CURVE]`` with a ``{ vel force }`` table: velocities in
mm/s ascending through (0, 0), rebound (extension) positive.  A ``.dpr`` holds one F-v curve: the
series stiffness, valves, gas force and play of the card go into the comments (``$`` lines and the
``(COMMENTS)`` block), the series stiffness also as a value to give a spring or bushing in series.
"""
from __future__ import annotations

from dampfit.common.output import atomic_write
from dampfit.models.exporters.registry import Exporter, register_exporter
from dampfit.models.exporters.helpers import fv_curve, one_line, summary_lines


def text(card) -> str:
    """The card as an Adams/VI-Rail damper property file (TeimOrbit ``.dpr``).

    Holds the quasi-static F-v curve (velocity in mm/s, force in N, rebound positive); what the
    curve cannot carry (series stiffness, valves, friction) is said in its comments.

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
    notes = summary_lines(card)
    out = ["$" + "-" * 69 + "MDI_HEADER",
           "[MDI_HEADER]",
           " FILE_TYPE     =  'dpr'",
           " FILE_VERSION  =  4.0",
           " FILE_FORMAT   =  'ASCII'",
           " (COMMENTS)",
           " {comment_string}"]
    out += [" '" + n.replace("'", '"') + "'" for n in notes]
    out += ["$" + "-" * 74 + "UNITS",
            "[UNITS]",
            " LENGTH  =  'mm'",
            " ANGLE   =  'degrees'",
            " FORCE   =  'newton'",
            " MASS    =  'kg'",
            " TIME    =  'second'"]
    out += ["$" + "-" * 74 + "CURVE"]
    out += [f"$ {n}" for n in notes]
    out += ["$ quasi-static force-velocity law, rebound (extension) positive",
            "[CURVE]",
            " { vel force }"]
    out += [f" {v * 1e3:16.6f} {f:16.6f}" for v, f in zip(vel, force)]
    return "\n".join(one_line(x, 400) for x in out) + "\n"


def write(card, path, force=False):
    """Write the ``.dpr`` file atomically.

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


register_exporter(Exporter("dpr", ".dpr", "Adams/VI-Rail damper property file (TeimOrbit)",
                           write))
