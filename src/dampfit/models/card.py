"""Damper cards: a tuned parameter set with everything needed to rebuild the model exactly.

Schema ``dampfit-card/1`` (JSON, SI units, documented in docs/card-schema.md):

```
schema        "dampfit-card/1"
model         composition of the damper, e.g. "maxwell+friction" (no measurement elements)
params        name -> {value, unit, min, max, stderr, vary, doc}     the damper
measurement   name -> {value, unit, stderr, doc}   bench terms fitted with it (load-cell offset,
              moving mass, channel delay, per-test offsets): kept apart, never exported
table_law     {v_m_per_s, f_n} when the law is a measured table
fv_table      {velocity_m_per_s, force_rebound_n, force_compression_n}   the card's F-v law
kstar         {frequency_hz, amplitude_m, k_storage_n_per_m, k_loss_n_per_m}  0.5-20 Hz
control       {input, unit, range, params: name -> polynomial or table in the input}  optional:
              a device whose parameters follow a control input (MR damper current)
actuator_law  {kind, signal, signal_unit, dead_band, gain, gain_unit, lever_arm_m,
              half_bogie_distance_m, note}  optional: the command law of a model with an
              actuator (models.actuator.ActuatorLaw)
provenance    {tool_version, created, data: [{file, sha256}], plan, fit: {...}, method}
```

Examples
--------
A card made from a model's values, written and read back (checked against the schema):

>>> import tempfile, pathlib
>>> from dampfit.models.card import Card, load_card
>>> card = Card.from_values("maxwell+linear", {"k_s": 20e6, "c": 2e5}, characterise=False)
>>> path = pathlib.Path(tempfile.mkdtemp()) / "yd.json"
>>> _ = card.save(path)
>>> back = load_card(path)
>>> back.model, back.params["k_s"]["value"], back.params["c"]["unit"]
('maxwell+linear', 20000000.0, 'N s/m')
"""
from __future__ import annotations

import datetime as _dt
import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dampfit.common.overrides import Overridable
from dampfit.common.output import atomic_write
from dampfit.models.cardschema import SCHEMA, CardError, check_card, read_card_json
from dampfit.models.compose import DamperModel, get_model
from dampfit.models.elements import TableLaw
from dampfit.models.params import ModelError

__all__ = ["SCHEMA", "Card", "CardError", "damper_model", "dumps", "load_card", "sha256"]


def sha256(path: str | Path) -> str:
    """SHA-256 of a file's bytes, read in 1 MiB chunks (for a card's provenance).

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    str
        The hexadecimal digest (64 characters).
    """
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


@dataclass(frozen=True)
class CardSections(Overridable):
    """The sections of a card beside its parameters (:meth:`Card.from_values`).

    Attributes
    ----------
    measurement : dict or None
        Measurement-chain terms (offset, delay, moving mass) with their values and units.
    provenance : dict or None
        Where the card comes from (tool, data, plan, fit).
    correlation : dict or None
        Correlations of the fitted parameters, ``"a,b"`` -> rho.
    control : ControlLaw, dict or None
        For a device whose parameters follow a control input
        (:class:`dampfit.models.control.ControlLaw`): the values given are then those of one
        operating point (the F-v table and K* are characterised there).
    actuator_law : ActuatorLaw, dict or None
        For a model with an actuator (:class:`dampfit.models.actuator.ActuatorLaw`; the F-v
        table and K* are the passive damper's, at a zero command).
    validity : dict or None
        The validity envelope of the tests fitted.
    kstar_grid : list or None
        The measured complex-stiffness grid.
    """

    measurement: dict | None = None
    provenance: dict | None = None
    correlation: dict | None = None
    control: object = None
    actuator_law: object = None
    validity: dict | None = None
    kstar_grid: list | None = None


@dataclass
class Card:
    """A damper card: everything needed to rebuild a tuned damper model, with its provenance.

    The fields are the sections of the ``dampfit-card/1`` JSON document (docs/card-schema.md);
    all values are SI (m, s, N, kg, K).

    Parameters
    ----------
    model : str
        Model name as :func:`dampfit.models.get_model` reads it (``"maxwell+friction"``).
    params : dict
        Damper parameters by name, each a record ``{"value", "unit", "min", "max", "stderr",
        "vary", "doc"}`` (SI values).
    measurement : dict, optional
        Measurement-chain terms (load-cell offset, moving mass, channel delay), kept apart
        from the damper.
    table_law : dict or None
        The measured F-v table of a ``+table`` law: ``{"v_m_per_s": [...], "f_n": [...]}``.
    fv_table : dict or None
        The quasi-static F-v characteristic of the card (velocity [m/s], rebound and
        compression force [N]).
    kstar : dict or None
        First-harmonic dynamic stiffness K', K'' [N/m] against frequency [Hz] at one
        amplitude [m].
    provenance : dict
        Data files with their SHA-256, plan, fit settings and warnings.
    correlation : dict
        Correlation of fitted parameters, ``"a,b" -> rho``.
    control : dict or None
        Parameters as functions of a control input (:meth:`ControlLaw.to_dict`).
    actuator_law : dict or None
        The command law of a model with an actuator (:meth:`ActuatorLaw.to_dict`).
    validity : dict or None
        The amplitudes, frequencies, velocities (and temperatures) of the tests it was
        fitted to (:mod:`dampfit.models.validity`): outside them the model is extrapolated.
    kstar_grid : list of dict or None
        One row per fitted test: ``test``, ``amplitude_mm``, ``frequency_hz``, the measured
        loop's first-harmonic ``storage_n_per_m`` and ``loss_n_per_m``, and the model's
        ``model_storage_n_per_m``, ``model_loss_n_per_m`` at the same stroke.
    """
    model: str
    params: dict[str, dict]
    measurement: dict[str, dict] = field(default_factory=dict)
    table_law: dict | None = None
    fv_table: dict | None = None
    kstar: dict | None = None
    provenance: dict = field(default_factory=dict)
    # correlation of the fitted parameters, "a,b" -> rho (with stderr: their covariance)
    correlation: dict = field(default_factory=dict)
    # parameters as functions of a control input (models.control.ControlLaw.to_dict)
    control: dict | None = None
    # the command law of an active damper (models.actuator.ActuatorLaw.to_dict)
    actuator_law: dict | None = None
    # the tests' amplitudes, frequencies, velocities, temperatures (models.validity)
    validity: dict | None = None
    # the measured complex stiffness per fitted test, the model's beside it
    kstar_grid: list | None = None

    def command_law(self):
        """The card's :class:`dampfit.models.actuator.ActuatorLaw`, or None."""
        if self.actuator_law is None:
            return None
        from dampfit.models.actuator import ActuatorLaw

        return ActuatorLaw.from_dict(self.actuator_law)

    def control_law(self):
        """The card's :class:`dampfit.models.control.ControlLaw`, or None."""
        if self.control is None:
            return None
        from dampfit.models.control import ControlLaw

        return ControlLaw.from_dict(self.control)

    # -- building ----------------------------------------------------------------------------
    @classmethod
    def from_values(cls, model: DamperModel | str, values: dict[str, float],
                    stderr: dict[str, float | None] | None = None, characterise: bool = True,
                    sections: CardSections | None = None, **overrides) -> Card:
        """A card of a model at given values.

        Parameters
        ----------
        model : DamperModel or str
            The model.
        values : dict
            Its parameter values (SI); missing ones take the defaults.
        stderr : dict, optional
            Their standard errors (SI).
        characterise : bool
            Fill the F-v table and K' K'' (:meth:`characterise`).
        sections : CardSections, optional
            The card's other sections (measurement terms, provenance, correlations, control
            law, actuator law, validity envelope, kstar grid).
        **overrides
            Fields of :class:`CardSections` to set (``provenance={...}``, ``control=LAW``).

        Returns
        -------
        Card
        """
        sec = CardSections.of(sections, **overrides)
        measurement, provenance, correlation = sec.measurement, sec.provenance, sec.correlation
        control, actuator_law = sec.control, sec.actuator_law
        validity, kstar_grid = sec.validity, sec.kstar_grid
        m = get_model(model)
        damper = damper_model(m)
        stderr = stderr or {}
        vals = m.params.resolve({k: v for k, v in values.items() if k in m.params})
        params = {p.name: {"value": vals[p.name], "unit": p.unit, "min": p.min, "max": p.max,
                           "stderr": stderr.get(p.name), "vary": p.vary, "doc": p.doc}
                  for p in damper.params}
        meas = dict(measurement or {})
        for p in m.measurement_params:
            meas.setdefault(p.name, {"value": vals[p.name], "unit": p.unit,
                                     "stderr": stderr.get(p.name), "doc": p.doc})
        table = None
        for e in damper.elements:
            if isinstance(e, TableLaw):
                table = {"v_m_per_s": e.v_points.tolist(), "f_n": e.f_points.tolist()}
        card = cls(model=damper.name, params=params, measurement=meas, table_law=table,
                   provenance=dict(provenance or {}),
                   correlation={k: float(v) for k, v in (correlation or {}).items()
                                if all(n in params for n in k.split(","))},
                   control=control if control is None or isinstance(control, dict)
                   else control.to_dict(),
                   actuator_law=actuator_law if actuator_law is None
                   or isinstance(actuator_law, dict) else actuator_law.to_dict(),
                   validity=validity, kstar_grid=kstar_grid)
        card.provenance.setdefault("created", _dt.datetime.now(_dt.timezone.utc).isoformat(
            timespec="seconds"))
        if characterise:
            card.characterise()
        return card

    def characterise(self, v_max: float = 0.3, frequencies=None, amplitude: float = 1e-3):
        """Fill the F-v table (quasi-static law) and K', K'' over 0.5-20 Hz."""
        from dampfit.models.frequency import simulated_kstar
        from dampfit.models.simulation import quasi_static_force

        model, values = self.build()
        spec = model.compile(values)
        v = np.linspace(0, v_max, 31)[1:]
        fr = quasi_static_force(spec, v).tolist()
        fc = quasi_static_force(spec, -v).tolist()
        self.fv_table = {"velocity_m_per_s": v.tolist(), "force_rebound_n": fr,
                         "force_compression_n": fc,
                         "note": "quasi-static law (valves closed, reference temperature)"}
        rng = self.fitted_speed_range()
        if rng is not None:
            self.fv_table["fitted_range_m_per_s"] = [rng[0], rng[1]]
            if v_max > rng[1]:
                self.fv_table["note"] += (f"; above {rng[1]:.3g} m/s, the fastest test "
                                          "fitted, the law is extrapolated")
        freqs = frequencies or [0.5, 1, 2, 3, 5, 7, 10, 15, 20]
        hs = simulated_kstar(model, values, freqs, amplitude, cycles=4, points_per_cycle=200)
        self.kstar = {"frequency_hz": list(map(float, freqs)), "amplitude_m": amplitude,
                      "k_storage_n_per_m": [h.k_storage for h in hs],
                      "k_loss_n_per_m": [h.k_loss for h in hs]}
        return self

    def fitted_speed_range(self) -> tuple[float, float] | None:
        """(slowest, fastest) peak rod speed [m/s] of the tests the card was identified from
        (``provenance.plan``); None when the card does not say.  Beyond it, whatever the card
        gives is extrapolated from its law."""
        v = [float(r["velocity_mms"]) * 1e-3 for r in self.provenance.get("plan") or []
             if r.get("velocity_mms")]
        return (min(v), max(v)) if v else None

    # -- using -------------------------------------------------------------------------------
    def build(self, with_measurement: bool = False,
              control: float | str | None = None) -> tuple[DamperModel, dict[str, float]]:
        """The model and its parameter values (damper only, or with the bench terms);
        ``control``: the operating point (SI value, or text such as "1.2A") at which a card
        with a control section is evaluated (default: its ``params`` as stored)."""
        # a table law is named '+table' in the model and rebuilt from the card's table
        name = "+".join(t for t in self.model.split("+") if t.strip() != "table")
        try:
            model = get_model(name)
        except ModelError as exc:
            raise CardError(f"card model {self.model!r}: {exc}") from None
        if self.table_law:
            model = model.extend(TableLaw(self.table_law["v_m_per_s"], self.table_law["f_n"]))
        values = {}
        for name, rec in self.params.items():
            if name not in model.params:
                raise CardError(f"card parameter {name!r} is not a parameter of {model.name}")
            values[name] = float(rec["value"])
        if with_measurement:
            for name, rec in self.measurement.items():
                el = {"offset": "offset", "mass": "inertia", "delay": "channel_delay"}.get(name)
                if el and not model.has(el):
                    model = model.extend(el)
                if name in model.params:
                    values[name] = float(rec["value"])
        law = self.control_law()
        if law is not None:
            for name in law.laws:
                if name not in model.params:
                    raise CardError(f"control.params.{name}: not a parameter of {model.name}")
        if control is not None:
            if law is None:
                raise CardError("the card has no control section: it has one operating point")
            if isinstance(control, str):
                from dampfit.models.control import parse_input

                u, q = parse_input(control)
                if q != law.quantity:
                    raise CardError(f"control {control}: the card's input is a {law.quantity} "
                                    f"({law.unit})")
            else:
                u = float(control)
            values = law.values_at(u, values)
        model.params.resolve(values)  # bounds check
        return model, values

    def to_dict(self) -> dict:
        """The card as its JSON document (``schema`` first, empty optional sections left out).

        Returns
        -------
        dict
            The ``dampfit-card/1`` document, ready for :func:`dumps`.
        """
        d = {"schema": SCHEMA, "model": self.model, "params": self.params,
             "measurement": self.measurement}
        for k in ("table_law", "fv_table", "kstar"):
            if getattr(self, k) is not None:
                d[k] = getattr(self, k)
        if self.correlation:
            d["correlation"] = self.correlation
        if self.control is not None:
            d["control"] = self.control
        if self.actuator_law is not None:
            d["actuator_law"] = self.actuator_law
        if self.validity is not None:
            d["validity"] = self.validity
        if self.kstar_grid is not None:
            d["kstar_grid"] = self.kstar_grid
        d["provenance"] = self.provenance
        return d

    def save(self, path, force: bool = False) -> Path:
        """Write the card as strict JSON, atomically.

        Parameters
        ----------
        path : str or Path
            Output file.
        force : bool
            Overwrite an existing file (refused otherwise).

        Returns
        -------
        Path
            The path written.
        """
        return atomic_write(path, dumps(self.to_dict()), force=force)


def dumps(doc: dict) -> str:
    """A card document as strict JSON text (a non-finite number, which JSON cannot hold, is
    null: e.g. a metric of a fit that had no data for it), as :func:`load_card` reads it."""
    return json.dumps(_finite(doc), indent=2, default=_json, allow_nan=False) + "\n"


def _finite(o):
    if isinstance(o, dict):
        return {k: _finite(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_finite(v) for v in o]
    if isinstance(o, np.ndarray):
        return _finite(o.tolist())
    if isinstance(o, (float, np.floating)) and not np.isfinite(o):
        return None
    return o


def _json(o):
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def damper_model(model: DamperModel) -> DamperModel:
    """The model without its measurement-chain elements."""
    keep = [e for e in model.elements if e.role != "measurement"]
    if len(keep) == len(model.elements):
        return model
    name = "+".join([model.name.split("+")[0]] + [
        t for t in model.name.split("+")[1:] if t not in ("inertia", "offset", "channel_delay")])
    return DamperModel(keep, name)


def load_card(path: str | Path) -> Card:
    """The card in ``path``, checked against ``dampfit-card/1`` (:mod:`dampfit.models.cardschema`):
    a CardError naming the file and the part when it does not match."""
    doc = read_card_json(path)
    check_card(doc, str(path))
    # (an example is in the module docstring: a card made, saved and read back)
    card = Card(model=doc["model"], params=doc["params"],
                measurement=doc.get("measurement") or {}, table_law=doc.get("table_law"),
                fv_table=doc.get("fv_table"), kstar=doc.get("kstar"),
                provenance=doc.get("provenance") or {}, correlation=doc.get("correlation") or {},
                control=doc.get("control"), actuator_law=doc.get("actuator_law"),
                validity=doc.get("validity"), kstar_grid=doc.get("kstar_grid"))
    try:
        card.build()
    except ModelError as exc:  # the checks above should have said it; never a traceback
        raise CardError(f"{path}: {exc}") from None
    return card
