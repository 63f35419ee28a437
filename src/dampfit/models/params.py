"""Named, unit-carrying, bounded model parameters.

A :class:`Param` is the unit of exchange between the models, the fitters and the damper
cards: it knows its name, SI unit, default value, physical bounds, whether a fitter should
vary it, and a one-line physical meaning.  Values are always SI inside the code.
"""
from __future__ import annotations

from dampfit.common.errors import InputError

from dataclasses import dataclass, field, replace
from collections.abc import Iterable, Mapping


class ModelError(InputError):
    """A model was asked for something it cannot do (unknown name, bad parameter...)."""


@dataclass(frozen=True)
class Param:
    """One physical parameter.

    name:  identifier (valid Python name, used in JSON and lmfit)
    unit:  SI unit string ("N/m", "N s/m", "m/s", "s", "kg", "N", "1/K", "-")
    value: default (also the starting value when nothing better is known)
    min, max: physical bounds (inclusive); ``vary`` says whether a fitter may move it.
    doc:   physical meaning, one line.
    """

    name: str
    unit: str
    value: float
    min: float = -float("inf")
    max: float = float("inf")
    vary: bool = True
    doc: str = ""

    def __post_init__(self) -> None:
        if not self.name.isidentifier():
            raise ModelError(f"parameter name {self.name!r} is not a valid identifier")
        if not (self.min <= self.value <= self.max):
            raise ModelError(
                f"default of {self.name} = {self.value} {self.unit} outside [{self.min}, {self.max}]"
            )

    def renamed(self, name: str) -> Param:
        """A copy under another name.

        Parameters
        ----------
        name : str
            The new (public) name.

        Returns
        -------
        Param
        """
        return replace(self, name=name)

    def with_value(self, value: float) -> Param:
        """A copy with another default value.

        Parameters
        ----------
        value : float
            The new default, in the parameter's SI unit (checked against the bounds).

        Returns
        -------
        Param
        """
        return replace(self, value=float(value))


@dataclass
class ParamSet:
    """Ordered collection of :class:`Param` with value lookup by name."""

    params: dict[str, Param] = field(default_factory=dict)

    @classmethod
    def of(cls, params: Iterable[Param]) -> ParamSet:
        """A set built from parameters, in their order.

        Parameters
        ----------
        params : iterable of Param
            The parameters; names must be unique.

        Returns
        -------
        ParamSet

        Raises
        ------
        ModelError
            On a duplicate name.
        """
        out = cls()
        for p in params:
            out.add(p)
        return out

    def add(self, p: Param) -> None:
        """Append a parameter.

        Parameters
        ----------
        p : Param
            The parameter; its name must be new.

        Raises
        ------
        ModelError
            On a duplicate name.
        """
        if p.name in self.params:
            raise ModelError(f"duplicate parameter name {p.name!r}")
        self.params[p.name] = p

    def __iter__(self):
        return iter(self.params.values())

    def __len__(self) -> int:
        return len(self.params)

    def __contains__(self, name: str) -> bool:
        return name in self.params

    def __getitem__(self, name: str) -> Param:
        try:
            return self.params[name]
        except KeyError:
            raise ModelError(
                f"unknown parameter {name!r}; known: {', '.join(self.params)}"
            ) from None

    def names(self) -> list[str]:
        """The parameter names, in order.

        Returns
        -------
        list of str
        """
        return list(self.params)

    def values(self) -> dict[str, float]:
        """The default values by name.

        Returns
        -------
        dict of str to float
            Name -> default value (SI).
        """
        return {n: p.value for n, p in self.params.items()}

    def resolve(self, values: Mapping[str, float] | None) -> dict[str, float]:
        """Defaults overridden by ``values``; unknown names are an error, bounds are checked."""
        out = self.values()
        for name, v in (values or {}).items():
            p = self[name]
            v = float(v)
            if not (p.min <= v <= p.max):
                raise ModelError(
                    f"{name} = {v:g} {p.unit} is outside its physical bounds [{p.min:g}, {p.max:g}]"
                )
            out[name] = v
        return out
