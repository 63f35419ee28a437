"""Options objects given whole or as keywords naming their fields: the one rule every
``XOptions.of`` follows."""
from __future__ import annotations

from dataclasses import fields, replace


def overridden(cls, options=None, overrides=None):
    """``options`` (or ``cls()``) with the fields named in ``overrides`` changed.

    Parameters
    ----------
    cls : type
        A dataclass of options.
    options : cls instance, optional
        The options to start from; default ``cls()``.
    overrides : dict, optional
        Field name -> value.

    Returns
    -------
    cls instance

    Raises
    ------
    TypeError
        A name that is no field of ``cls`` (the message lists the fields).

    Examples
    --------
    >>> from dataclasses import dataclass
    >>> @dataclass(frozen=True)
    ... class Opts:
    ...     folds: int = 3
    ...     progress: bool = True
    >>> overridden(Opts, None, {"progress": False})
    Opts(folds=3, progress=False)
    """
    names = {f.name for f in fields(cls)}
    bad = sorted(set(overrides or {}) - names)
    if bad:
        raise TypeError(f"unexpected option {bad[0]!r}; the options of {cls.__name__} are "
                        f"{', '.join(sorted(names))}")
    return replace(options if options is not None else cls(), **(overrides or {}))


class Overridable:
    """A mixin for options dataclasses: ``Options.of(options, **overrides)``."""

    @classmethod
    def of(cls, options=None, **overrides):
        """Options from an object and keywords naming its fields (the keywords win).

        Parameters
        ----------
        options : instance of this class, optional
            The options to start from (default: the defaults).
        **overrides
            Fields to change.

        Returns
        -------
        instance of this class

        Raises
        ------
        TypeError
            A keyword that is no field.
        """
        return overridden(cls, options, overrides)
