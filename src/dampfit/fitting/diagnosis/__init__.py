"""Diagnosis: where the base model's force is wrong, which physical effect explains it, the
extended model, and its gain on tests the fit did not see.

The package, by job:

- :mod:`.result`: :class:`Diagnosis`, :class:`Finding`, their JSON and text;
- :mod:`.laws`: law-shape checks of a fitted dashpot law (a step at v = 0, bounds, shape);
- :mod:`.residual`: the residual described in engineering terms, the causes it names;
- :mod:`.scoring`: the score test of the catalogue's effects;
- :mod:`.holdout`: held-out splits (:class:`HoldOutSplitter`) and the held-out NRMSE;
- :mod:`.device`: what the device is when not a hydraulic damper;
- :mod:`.rules`: every decision of the search as a pure function, its thresholds in one table
  (:data:`THRESHOLDS`);
- :mod:`.search`: the search (:class:`EffectSearch`), its stages in :mod:`.propose`,
  :mod:`.judge`, :mod:`.accept`, :mod:`.prune` and :mod:`.verdict`, the helpers they share in
  :mod:`.common`;
- :mod:`.entry`: :func:`diagnose` (and a device with a control input).
"""
from __future__ import annotations

from dampfit.fitting.diagnosis.device import (ELASTIC_LOSS_DEG, ELASTIC_MODEL, LAW_SCALING,
                                              device_summary, elastic_summary, friction_device,
                                              friction_levels)
from dampfit.fitting.diagnosis.holdout import (HoldOut, HoldOutSplitter, cycle_blocks, folds_of,
                                               holdout_nrmse, holdout_splits)
from dampfit.fitting.diagnosis.lawshape import (base_law_questions, degeneracy_findings,
                                            law_degeneracy, law_force_max, law_shape_evidence)
from dampfit.fitting.diagnosis.residual import (cycle_energies, describe_residual,
                                                gas_pressure_of, loop_parting, named_effects,
                                                static_forces, temperature_trends, test_scales,
                                                where_unexplained)
from dampfit.fitting.diagnosis.document import Diagnosis, DiagnosisError, Finding, diagnosis_document
from dampfit.fitting.diagnosis.scoring import base_jacobian, delay_guesses, score_effects
from dampfit.fitting.diagnosis.entry import control_groups, diagnose, diagnose_by_control
from dampfit.fitting.diagnosis.options import DiagnoseOptions
from dampfit.fitting.diagnosis.holdout import rank_starts
from dampfit.fitting.diagnosis.rules import ACCURACY, MIN_HOLDOUT_GAIN, THRESHOLDS
from dampfit.fitting.diagnosis.search import EffectSearch

__all__ = [
                                              "ACCURACY",
                                              "ELASTIC_LOSS_DEG",
                                              "ELASTIC_MODEL",
                                              "LAW_SCALING",
                                              "MIN_HOLDOUT_GAIN",
                                              "THRESHOLDS",
                                              "DiagnoseOptions",
                                              "Diagnosis",
                                              "DiagnosisError",
                                              "EffectSearch",
                                              "Finding",
                                              "HoldOut",
                                              "HoldOutSplitter",
                                              "base_jacobian",
                                              "base_law_questions",
                                              "control_groups",
                                              "cycle_blocks",
                                              "cycle_energies",
                                              "degeneracy_findings",
                                              "delay_guesses",
                                              "describe_residual",
                                              "device_summary",
                                              "diagnose",
                                              "diagnose_by_control",
                                              "diagnosis_document",
                                              "elastic_summary",
                                              "folds_of",
                                              "friction_device",
                                              "friction_levels",
                                              "gas_pressure_of",
                                              "holdout_nrmse",
                                              "holdout_splits",
                                              "law_degeneracy",
                                              "law_force_max",
                                              "law_shape_evidence",
                                              "loop_parting",
                                              "named_effects",
                                              "rank_starts",
                                              "score_effects",
                                              "static_forces",
                                              "temperature_trends",
                                              "test_scales",
                                              "where_unexplained",
]
