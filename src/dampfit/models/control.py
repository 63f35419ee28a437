r"""Parameters that follow a control input: the coil current I [A] of an MR damper (or a
command voltage u [V]).

A device with a control input is one model whose parameters are functions of the input; a
test at a constant input is one operating point.  For the Bingham model

.. math:: F = f_c(I)\,\mathrm{sign}(\dot x) + c_0(I)\,\dot x + f_0

each law is either a low-order polynomial :math:`p(u) = \sum_{j=0}^{m} a_j u^j` (m <= 2, the
coefficients in the parameter's unit per unit of input to the j) or a table
:math:`(u_i, p_i)` interpolated linearly and held at its end values outside (a yield stress
that saturates with the field is not extrapolated linearly).  A :class:`ControlLaw` carries
the input's name and unit, the laws per parameter, the input range the laws were identified
over, and evaluates the parameter set at an operating point; it is the ``control`` section of
a damper card (docs/card-schema.md).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dampfit.models.params import ModelError

QUANTITY_UNIT = {"current": "A", "voltage": "V"}


@dataclass
class ParamLaw:
    """One parameter against the input: ``kind`` "polynomial" (``coefficients`` a_0..a_m,
    ascending powers, with their ``stderr`` and covariance) or "table" (``points`` u_i and
    ``values`` p_i)."""

    kind: str
    coefficients: list[float] = field(default_factory=list)
    stderr: list[float | None] = field(default_factory=list)
    covariance: list[list[float]] | None = None
    points: list[float] = field(default_factory=list)
    values: list[float] = field(default_factory=list)
    unit: str = ""

    def __post_init__(self) -> None:
        if self.kind == "polynomial":
            if not 1 <= len(self.coefficients) <= 3:
                raise ModelError("a control polynomial has 1 to 3 coefficients (order <= 2), "
                                 f"got {len(self.coefficients)}")
        elif self.kind == "table":
            u = np.asarray(self.points, dtype=float)
            if len(u) < 1 or len(u) != len(self.values):
                raise ModelError("a control table needs points and values of equal length")
            if np.any(np.diff(u) <= 0):
                raise ModelError("control table points must be strictly ascending")
        else:
            raise ModelError(f"control law kind {self.kind!r}: expected polynomial or table")

    def __call__(self, u: float) -> float:
        if self.kind == "polynomial":
            return float(np.polynomial.polynomial.polyval(u, self.coefficients))
        return float(np.interp(u, self.points, self.values))

    def std(self, u: float) -> float | None:
        """Standard error of the law at u (polynomial with a covariance), else None."""
        if self.kind != "polynomial" or self.covariance is None:
            return None
        g = np.array([u ** j for j in range(len(self.coefficients))])
        return float(np.sqrt(max(g @ np.asarray(self.covariance) @ g, 0.0)))

    def to_dict(self) -> dict:
        """The law as the JSON of a card's ``control.params.NAME``.

        Returns
        -------
        dict
            ``{"kind": "polynomial", "coefficients", "stderr"[, "covariance"], "unit"}`` or
            ``{"kind": "table", "points", "values", "unit"}``.
        """
        if self.kind == "polynomial":
            d = {"kind": "polynomial", "coefficients": [float(c) for c in self.coefficients],
                 "stderr": [None if s is None else float(s) for s in self.stderr]}
            if self.covariance is not None:
                d["covariance"] = [[float(c) for c in row] for row in self.covariance]
        else:
            d = {"kind": "table", "points": [float(u) for u in self.points],
                 "values": [float(v) for v in self.values]}
        d["unit"] = self.unit
        return d

    @classmethod
    def from_dict(cls, d: dict) -> ParamLaw:
        """A law from its card JSON (:meth:`to_dict`).

        Parameters
        ----------
        d : dict
            The law's document; needs ``kind``.

        Returns
        -------
        ParamLaw

        Raises
        ------
        ModelError
            If ``d`` is not a document with a ``kind``.
        """
        if not isinstance(d, dict) or "kind" not in d:
            raise ModelError("a control law needs a 'kind' (polynomial or table)")
        return cls(kind=d["kind"], coefficients=list(d.get("coefficients") or []),
                   stderr=list(d.get("stderr") or []), covariance=d.get("covariance"),
                   points=list(d.get("points") or []), values=list(d.get("values") or []),
                   unit=str(d.get("unit", "")))


@dataclass
class ControlLaw:
    """The parameters of a model as functions of its control input."""

    quantity: str                       # "current" | "voltage"
    laws: dict[str, ParamLaw]
    range: tuple[float, float] | None = None  # inputs the laws were identified over
    note: str = ""

    def __post_init__(self) -> None:
        if self.quantity not in QUANTITY_UNIT:
            raise ModelError(f"control input {self.quantity!r}: expected current or voltage")

    @property
    def unit(self) -> str:
        """SI unit of the control input: ``"A"`` for a current, ``"V"`` for a voltage.

        Returns
        -------
        str
        """
        return QUANTITY_UNIT[self.quantity]

    def values_at(self, u: float, base: dict[str, float] | None = None) -> dict[str, float]:
        """The parameter values at the input u (SI): ``base`` with each law evaluated."""
        out = dict(base or {})
        for name, law in self.laws.items():
            out[name] = law(u)
        return out

    def outside(self, u: float) -> bool:
        """Whether u lies outside the inputs the laws were identified over."""
        if self.range is None:
            return False
        lo, hi = self.range
        return u < lo - 1e-9 * max(abs(lo), 1.0) or u > hi + 1e-9 * max(abs(hi), 1.0)

    def to_dict(self) -> dict:
        """The card's ``control`` section.

        Returns
        -------
        dict
            ``{"input", "unit", "params": {name: law}}`` plus ``range`` [lowest, highest input]
            and ``note`` when known.
        """
        d = {"input": self.quantity, "unit": self.unit,
             "params": {k: v.to_dict() for k, v in self.laws.items()}}
        if self.range is not None:
            d["range"] = [float(self.range[0]), float(self.range[1])]
        if self.note:
            d["note"] = self.note
        return d

    @classmethod
    def from_dict(cls, d: dict) -> ControlLaw:
        """The control law from a card's ``control`` section, checked.

        Parameters
        ----------
        d : dict
            The section: ``input`` (``"current"`` or ``"voltage"``), ``unit`` (SI), ``params``
            (parameter name -> law), optional ``range`` and ``note``.

        Returns
        -------
        ControlLaw

        Raises
        ------
        ModelError
            Naming the key that is missing or wrong.
        """
        if not isinstance(d, dict):
            raise ModelError("the control section must be an object")
        q = d.get("input")
        if q not in QUANTITY_UNIT:
            raise ModelError(f"control.input {q!r}: expected current or voltage")
        if d.get("unit", QUANTITY_UNIT[q]) != QUANTITY_UNIT[q]:
            raise ModelError(f"control.unit {d.get('unit')!r}: a {q} is in "
                             f"{QUANTITY_UNIT[q]} (SI)")
        params = d.get("params")
        if not isinstance(params, dict) or not params:
            raise ModelError("control.params must map parameter names to laws")
        laws = {}
        for k, v in params.items():
            try:
                laws[k] = ParamLaw.from_dict(v)
            except ModelError as exc:
                raise ModelError(f"control.params.{k}: {exc}") from None
        rng = d.get("range")
        return cls(q, laws, None if rng is None else (float(rng[0]), float(rng[1])),
                   str(d.get("note", "")))


def parse_input(text: str) -> tuple[float, str]:
    """'1.2A' -> (1.2, 'current'); '500mA' -> (0.5, 'current'); '0.87V' -> (0.87, 'voltage')."""
    import re

    m = re.match(r"^\s*([-+]?\d+(?:[.,]\d+)?(?:[eE][-+]?\d+)?)\s*(mA|mV|A|V)\s*$", str(text),
                 re.IGNORECASE)
    if not m:
        raise ModelError(f"{text!r}: expected a current or a voltage with its unit, e.g. 1.2A, "
                         "500mA, 0.87V")
    unit = m.group(2).lower()
    f = 1e-3 if unit.startswith("m") else 1.0
    return float(m.group(1).replace(",", ".")) * f, "current" if unit.endswith("a") else "voltage"
