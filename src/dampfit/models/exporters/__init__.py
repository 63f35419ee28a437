"""Exporters of damper cards for simulators, one module per format behind one registry.

    from dampfit.models.exporters import export, EXPORTERS
    export(card, "dpr", "yaw.dpr")            # refuses to overwrite without force=True

Every exporter writes atomically (a temporary name, then a rename), writes only the damper
(the card's measurement terms - load-cell offset, moving mass, channel delay - are never
exported) and says in the file what it could not carry (a ``.dpr`` holds one F-v curve: the
series stiffness and the valves go into its comments).  Formats:

==========  =========================================================================
json        the card itself (schema dampfit-card/1, docs/card-schema.md)
dpr         Adams/Car, VI-Rail damper property file (TeimOrbit), F-v curve
subvar      Simpack subvar file: series stiffness, damping, F-v input-function table
csv         folder with fv.csv (F-v characteristic) and kstar.csv (K', K'' over f)
modelica    Modelica model of the whole card: series spring, law table, friction, play, gas, valves
fmu         FMI 2.0 co-simulation FMU (C code compiled with gcc, linux64)
==========  =========================================================================

A card with an actuator (an active yaw damper, :mod:`dampfit.models.actuator`) goes to json
and fmu (an input ``force_command``); dpr, subvar and modelica have no command input and refuse
it in one line.  csv writes its passive characteristic (zero command).

Adding a format: a module with ``register_exporter(Exporter(name, suffix, doc, write))``
where ``write(card, path, force)`` writes the file; import it below.
"""
from __future__ import annotations

from dampfit.models.exporters.registry import (EXPORTERS, NO_COMMAND_INPUT, ExportError,
                                               Exporter, export, register_exporter)
from dampfit.models.exporters import jsoncard, dpr, subvar, csvtables, modelica, fmu  # noqa: F401  (registration)

__all__ = ["EXPORTERS", "NO_COMMAND_INPUT", "ExportError", "Exporter", "export",
           "register_exporter"]
