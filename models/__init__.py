"""dampfit damper models: element laws, composed models, the compiled simulation core,
frequency-domain characterisation.  Imports neither ``bench`` nor ``fitting``."""
from . import laws
from .compose import DamperModel, bilinear_values, get_model, model_doc, model_names, register_model
from .elements import Element, TableLaw, element_class, element_names, register_element
from .frequency import first_harmonic
from .params import ModelError, Param, ParamSet
from .simulate import SimResult, Stepper, internal_step, simulate

__all__ = [
    "laws", "DamperModel", "bilinear_values", "get_model", "model_doc", "model_names",
    "register_model", "Element", "TableLaw", "element_class", "element_names",
    "register_element", "first_harmonic", "ModelError", "Param", "ParamSet", "SimResult",
    "Stepper", "internal_step", "simulate",
]
