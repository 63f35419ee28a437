"""MATLAB ``.mat`` files: v4/v5/v7 with ``scipy.io.loadmat``, v7.3 (HDF5) with ``h5py``.

What is read, in either version:

- plain vectors of equal length (``time``, ``Weg_mm``, ``force``), at the top level or as the
  fields of a struct (``test1.time``, ``test1.Kraft``: one record per struct that holds a
  displacement and a force);
- a field that is itself a struct of data and unit (``s.force.data``, ``s.force.unit``; also
  ``values``/``samples`` and ``units``);
- a plain matrix (samples x channels, or channels x samples when it is wider than tall),
  named by a cell array of names beside it (``names``/``labels``/``channels``/``header``/
  ``columns``, and ``units``), else by position (``--column force=4`` or a column map, as for
  a headerless text file);
- a sample rate (``fs``, ``Fs``, ``rate``, ``sample_rate``, ``SampleRate`` in Hz, or ``dt``/
  ``Ts`` in s) when there is no time vector.

Names and units go through the same header parsing and channel aliases as a CSV header
(``Kraft [kN]`` as a unit field, ``force_kn`` in a name).  v7.3 is MATLAB's HDF5 layout: a
512-byte text header, each variable a dataset (column-major, so transposed here) with a
``MATLAB_class`` attribute, structs as groups, strings as uint16, cells as references into
``#refs#``.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from dampfit.bench.record import IngestError, RawRecord
from dampfit.bench.readers.columns import Options, with_map
from dampfit.bench.readers.binarytables import Table, column, equal_length, records

LABEL_KEYS = ("names", "labels", "channels", "channelnames", "header", "headers", "columns",
              "columnnames", "varnames", "signals")
UNIT_KEYS = ("units", "unit", "unitnames")
DATA_KEYS = ("data", "values", "samples", "value", "signal")
RATE_KEYS = {"fs": 1.0, "rate": 1.0, "samplerate": 1.0, "sample_rate": 1.0, "samplingrate": 1.0,
             "sampling_rate": 1.0, "dt": -1.0, "ts": -1.0}


def is_v73(head: bytes) -> bool:
    """Whether the first bytes of a ``.mat`` file say MATLAB v7.3 (an HDF5 file, read with h5py).

    Parameters
    ----------
    head : bytes
        The file's first 520 bytes or more.

    Returns
    -------
    bool
    """
    return b"MATLAB 7.3" in head[:128] or head[512:520] == b"\x89HDF\r\n\x1a\n"


# --------------------------------------------------------------------------------- loading
def _from_v5(obj):
    """scipy's objects as plain Python: dict (struct), str, list[str] (cell of strings),
    np.ndarray (numeric), or None (anything else)."""
    from scipy.io.matlab import mat_struct

    if isinstance(obj, mat_struct):
        return {k: _from_v5(getattr(obj, k)) for k in obj._fieldnames}
    if isinstance(obj, str):
        return obj
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind in "fiub":
            return obj.astype(float)
        if obj.dtype.kind == "U":
            return [str(s).strip() for s in obj.ravel()]
        if obj.dtype == object:
            items = [_from_v5(o) for o in obj.ravel()]
            if items and all(isinstance(i, str) for i in items):
                return items
            return None
    if isinstance(obj, (int, float, np.integer, np.floating)) and not isinstance(obj, bool):
        return np.asarray(float(obj))
    return None


def _load_v5(path: Path) -> dict:
    import scipy.io

    try:
        doc = scipy.io.loadmat(str(path), squeeze_me=True, struct_as_record=False)
    except NotImplementedError:  # scipy says "use HDF reader for matlab v7.3 files"
        return _load_v73(path)
    except Exception as exc:
        raise IngestError(f"{path}: not a readable MATLAB .mat file ({type(exc).__name__}: "
                          f"{exc}); expected a MAT-file saved by MATLAB or scipy.io.savemat") from None
    return {k: _from_v5(v) for k, v in doc.items() if not k.startswith("__")}


def _h5_value(f, node):
    import h5py

    if isinstance(node, h5py.Group):
        return {k: _h5_value(f, node[k]) for k in node if not k.startswith("#")}
    cls = node.attrs.get("MATLAB_class", b"")
    cls = cls.decode() if isinstance(cls, bytes) else str(cls)
    if node.attrs.get("MATLAB_empty", 0):
        return None
    data = node[()]
    if cls == "char":
        return "".join(chr(c) for c in np.asarray(data).T.ravel() if c)
    if cls == "cell":
        items = [_h5_value(f, f[ref]) for ref in np.asarray(data).T.ravel()]
        return items if items and all(isinstance(i, str) for i in items) else None
    if cls == "logical" or np.asarray(data).dtype.kind in "fiub":
        # MATLAB stores column-major: an N x 4 matrix is a (4, N) dataset
        return np.squeeze(np.asarray(data, dtype=float).T)
    return None


def _load_v73(path: Path) -> dict:
    import h5py

    try:
        with h5py.File(str(path), "r") as f:
            return {k: _h5_value(f, f[k]) for k in f if not k.startswith("#")}
    except (OSError, KeyError, ValueError) as exc:
        raise IngestError(f"{path}: not a readable MATLAB v7.3 (HDF5) file ({exc}); expected "
                          "a MAT-file saved with -v7.3") from None


# ---------------------------------------------------------------------------------- tables
def _key(k: str) -> str:
    return k.lower().replace(" ", "")


def _tables(tree: dict, label: str, src: str, out: list[Table]) -> None:
    at = len(out)  # this level's vectors come before the tables of its sub-structs
    labels = next((v for k, v in tree.items() if _key(k) in LABEL_KEYS and isinstance(v, list)),
                  None)
    unitlist = next((v for k, v in tree.items() if _key(k) in UNIT_KEYS and isinstance(v, list)),
                    None)
    rate = None
    for k, v in tree.items():
        if _key(k) in RATE_KEYS and isinstance(v, np.ndarray) and v.size == 1 and v > 0:
            rate = float(v) if RATE_KEYS[_key(k)] > 0 else 1.0 / float(v)
    vectors = []
    for k, v in tree.items():
        where = f"{label}.{k}" if label else k
        if isinstance(v, dict):
            data = next((v[d] for d in v if _key(d) in DATA_KEYS
                         and isinstance(v[d], np.ndarray)), None)
            unit = next((v[u] for u in v if _key(u) in UNIT_KEYS and isinstance(v[u], str)), None)
            if data is not None and data.ndim == 1:  # s.force.data, s.force.unit
                vectors.append(column(where, k, unit, data, None, src))
            else:
                _tables(v, where, src, out)
        elif isinstance(v, np.ndarray) and v.ndim == 1 and v.size >= 2:
            vectors.append(column(where, k, None, v, None, src))
        elif isinstance(v, np.ndarray) and v.ndim == 2 and min(v.shape) >= 2:
            m, note = v, []
            if v.shape[1] > v.shape[0]:
                m = v.T
                note = [f"{where}: {v.shape[0]} rows x {v.shape[1]} columns read as "
                        f"{v.shape[0]} channels in rows"]
            k_ = m.shape[1]
            if labels is not None and len(labels) == k_:
                units = unitlist if unitlist is not None and len(unitlist) == k_ else [None] * k_
                cols = [column(str(labels[j]), str(labels[j]), units[j], m[:, j], j + 1, src)
                        for j in range(k_)]
                out.append(Table(where, cols, False, rate, notes=note))
            else:
                cols = [column(f"{where}(:,{j + 1})", f"column {j + 1}", None, m[:, j], j + 1,
                               src) for j in range(k_)]
                out.append(Table(where, cols, True, rate, notes=note))
    vectors = equal_length(vectors)
    for j, c in enumerate(vectors):
        c.position = j + 1
    if vectors:
        out.insert(at, Table(label or "variables", vectors, False, rate))


def read_mat(path: str | Path, options: Options | None = None) -> list[RawRecord]:
    """Read a MATLAB .mat file; one record per table with a displacement and a force."""
    path = Path(path)
    opts, mapfile = with_map(path, options or Options())
    try:
        with open(path, "rb") as fh:
            head = fh.read(1024)
    except OSError as exc:
        raise IngestError(f"{path}: cannot be read ({exc.strerror})") from None
    if len(head) < 128:
        raise IngestError(f"{path}: {len(head)} bytes: too short for a MAT-file (a 128-byte "
                          "MATLAB header expected)")
    v73 = is_v73(head)
    tree = _load_v73(path) if v73 else _load_v5(path)
    version = "v7.3 (HDF5, h5py)" if v73 else "v5 (scipy.io.loadmat)"
    tables: list[Table] = []
    _tables(tree, "", str(path), tables)
    notes = [f"read as a MATLAB {version} file"]
    if mapfile:
        notes.append(f"columns named by the column map {mapfile}")
    return records(str(path), tables, opts, "variable or struct", notes,
                   {"format": f"MATLAB {version}", "variables": sorted(tree)})
