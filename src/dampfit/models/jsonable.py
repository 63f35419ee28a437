"""numpy values as JSON: the ``default`` of ``json.dumps`` for numpy scalars and arrays (a
module of its own, so that a command writing JSON imports nothing heavier than numpy)."""
from __future__ import annotations

import numpy as np


def to_json(o):
    """``o`` as a plain Python value: numpy booleans, numbers and arrays.

    Parameters
    ----------
    o : object
        What ``json.dumps`` could not serialise.

    Returns
    -------
    bool, int, float or list

    Raises
    ------
    TypeError
        For anything else.
    """
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")
