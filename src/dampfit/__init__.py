"""dampfit: plan damper characterisation tests, ingest bench logs, identify and diagnose damper
models, export damper cards for vehicle simulators.

The packages, bottom to top (each imports only those below it; checked by import-linter):

- :mod:`dampfit.common`: atomic output, figures, progress, version
- :mod:`dampfit.models`: damper physics, the simulation kernel, cards and exporters
- :mod:`dampfit.bench`: test planning, the virtual bench, log readers, conditioning
- :mod:`dampfit.fitting`: identification with lmfit, diagnosis, fit and diagnosis reports
- :mod:`dampfit.acceptance` and :mod:`dampfit.vehicle`: the acceptance desk and fleets; the
  railway vehicle that consumes cards
- :mod:`dampfit.cli`: the ``dampfit`` program

Importing :mod:`dampfit` loads nothing heavy: each package loads on first use."""
from __future__ import annotations


def __getattr__(name: str):
    if name == "__version__":  # looked up on demand: metadata is not read at every start
        from dampfit.common.version import tool_version

        return tool_version()
    raise AttributeError(f"module 'dampfit' has no attribute {name!r}")
