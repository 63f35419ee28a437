"""dampfit damper models: element laws, composed models, the compiled simulation core,
frequency-domain characterisation.  Imports neither ``bench`` nor ``fitting``.

The names below are loaded on first use (PEP 562): ``import models`` costs nothing until a
model is built, so that commands which never simulate (``dampfit --help``, ``dampfit plan``)
do not load numba, scipy or the kernel."""
from __future__ import annotations

import importlib

_WHERE = {
    "laws": None, "kernel": None, "frequency": None, "card": None, "exporters": None,
    "DamperModel": "compose", "bilinear_values": "compose", "get_model": "compose",
    "model_doc": "compose", "model_names": "compose", "register_model": "compose",
    "Element": "elements", "TableLaw": "elements", "element_class": "elements",
    "element_names": "elements", "register_element": "elements",
    "first_harmonic": "frequency",
    "ModelError": "params", "Param": "params", "ParamSet": "params",
    "SimResult": "simulation", "SimulationOptions": "simulation", "Stepper": "simulation",
    "internal_step": "simulation",
    "simulate": "simulation", "simulation": None,
}

__all__ = [
    "DamperModel",
    "Element",
    "ModelError",
    "Param",
    "ParamSet",
    "SimResult",
    "SimulationOptions",
    "Stepper",
    "TableLaw",
    "bilinear_values",
    "element_class",
    "element_names",
    "first_harmonic",
    "get_model",
    "internal_step",
    "laws",
    "model_doc",
    "model_names",
    "register_element",
    "register_model",
    "simulate",
]


def __getattr__(name: str):
    if name not in _WHERE:
        raise AttributeError(f"module 'models' has no attribute {name!r}")
    mod = _WHERE[name]
    if mod is None:
        value = importlib.import_module(f".{name}", __name__)
    else:
        # the model registry fills itself when compose is imported: load it with any name
        importlib.import_module(".compose", __name__)
        value = getattr(importlib.import_module(f".{mod}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_WHERE))
