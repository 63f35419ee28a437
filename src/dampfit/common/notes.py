"""Warnings and remarks as records: a :class:`Note` is the sentence a person reads *and* a
``kind`` that code tests, so no code has to search prose for a phrase.

A Note is a ``str`` (the sentence): it prints, joins, compares and serialises to JSON exactly
as the plain strings it replaces, so every JSON document keeps its lists of sentences; the
kinds go beside them where a machine needs them (``warning_kinds`` of a card's fit
provenance).  Kinds are short stable identifiers, ``area.what`` (``fit.not_identified``,
``ingest.skipped``); :data:`KINDS` lists those the code emits with what each means."""
from __future__ import annotations

import re

KINDS = {
    # fits
    "fit.not_identified": "a parameter (or a pair) the tests cannot identify",
    "fit.on_bound": "a parameter ended on its bound",
    "fit.not_converged": "the optimiser stopped without converging",
    "fit.singular": "the Jacobian is singular at the solution",
    "fit.test_outlier": "one test is met far worse than the others",
    "fit.single_frequency": "one frequency only: a time constant is not identifiable",
    "fit.control": "remarks of a fit per operating point of a control input",
    # reading and conditioning
    "ingest.skipped": "a file or record was skipped (its reason follows)",
    "ingest.reader": "what a reader said of a file (lines dropped, a unit guessed)",
    "ingest.gaps": "gaps or dropouts: the record is cut there",
    "ingest.sign": "the force sign convention (flipped, left, or not judged)",
    "ingest.quality": "a test's quality remark",
    "ingest.unused_time": "time outside any test, not used",
    "ingest.control": "a control input given and found in the file disagree",
    "ingest.names": "test names: duplicates numbered, or a manifest that differs",
    # diagnosis
    "diagnosis.caveat": "a caveat of an accepted effect (its size, what it may stand in for)",
    "diagnosis.control": "the diagnosis of a device with a control input",
    "diagnosis.holdout_alike": "measured alike, the final model does not gain what each "
                               "finding had to over the base model on held-out cycles",
    "other": "not classified",
}


class Note(str):
    """A sentence with a kind.

    Parameters
    ----------
    kind : str
        What it is about (a key of :data:`KINDS`, or another ``area.what`` identifier).
    text : str
        The sentence a person reads.

    Examples
    --------
    >>> n = Note("fit.not_identified", "tau not identified by these tests")
    >>> n == "tau not identified by these tests", n.kind
    (True, 'fit.not_identified')
    """

    kind: str

    def __new__(cls, kind: str, text: str):
        obj = super().__new__(cls, text)
        obj.kind = kind
        return obj

    def __reduce__(self):  # pickled for Dask workers: kind and text both travel
        return (Note, (self.kind, str(self)))

    def __repr__(self) -> str:
        return f"Note({self.kind!r}, {str(self)!r})"

    def prefixed(self, prefix: str) -> Note:
        """The same note with ``prefix`` put before its sentence.

        Parameters
        ----------
        prefix : str
            What to put first (a file name, a test name, with its separator).

        Returns
        -------
        Note
            A new note of the same kind.
        """
        return Note(self.kind, prefix + str(self))

    def to_dict(self) -> dict:
        """The note as a JSON record.

        Returns
        -------
        dict
            ``{"kind": ..., "text": ...}``.
        """
        return {"kind": self.kind, "text": str(self)}


def kind_of(text) -> str:
    """The kind of a note.

    Parameters
    ----------
    text : Note or str
        A note, or a plain string (as written by an older version).

    Returns
    -------
    str
        Its ``kind``; ``"other"`` for a plain string.
    """
    return getattr(text, "kind", "other")


def note(kind: str, text: str) -> Note:
    """Make a :class:`Note` (short to write at the call sites).

    Parameters
    ----------
    kind : str
        The kind, ``area.what`` (a key of :data:`KINDS`).
    text : str
        The sentence.

    Returns
    -------
    Note
        ``Note(kind, text)``.
    """
    return Note(kind, text)


_FILE_WARNING = re.compile(r"^(?P<file>[^:\s][^:]*\.[A-Za-z0-9]+): (?P<text>.+)$", re.S)
# a fit's remark at one operating point of a control input (fitting.bycontrol)
_POINT_WARNING = re.compile(r"^at (?P<point>[-+0-9.eE]+) (?P<unit>A|V): (?P<text>.+)$", re.S)
SAME_WARNING_FILES = 3   # the same warning on this many files (or operating points) is said once


def collapse_warnings(warnings: list[str], kinds: list[str] | None = None
                      ) -> list[tuple[str, str]]:
    """The warnings as the text says them: one that names a file and says the same of
    :data:`SAME_WARNING_FILES` or more files (a campaign read with one missing unit) is said
    once, with how many files and the first two; a fit's remark the same at as many operating
    points of a control input once, with the points; the others as they are, in their order.
    A file's warning of unknown kind is about the data.

    Parameters
    ----------
    warnings : list of str
    kinds : list of str, optional
        Each warning's kind (as long as ``warnings``; by default :func:`kind_of` each).

    Returns
    -------
    list of (str, str)
        (text, kind) pairs.

    Examples
    --------
    >>> w = [f"run{i}.dat: no unit for time: assumed s" for i in range(4)] + ["a fit note"]
    >>> collapse_warnings(w, ["other"] * 4 + ["fit"])[0][0]
    'no unit for time: assumed s (4 files: run0.dat, run1.dat, ...)'
    """
    if kinds is None:
        kinds = [kind_of(w) for w in warnings]
    groups: dict[tuple, list[str]] = {}     # (what, kind, sentence, unit) -> files or points
    for i, (w, k) in enumerate(zip(warnings, kinds)):
        if m := _FILE_WARNING.match(w):
            kind = "ingest" if k in ("", "other") else k
            groups.setdefault(("file", kind, m["text"], ""), []).append(m["file"])
        elif m := _POINT_WARNING.match(w):
            groups.setdefault(("point", k, m["text"], m["unit"]), []).append(m["point"])
        else:
            groups[("one", k, w, str(i))] = [w]
    out = []
    for (what, k, text, unit), items in groups.items():
        if what == "one":
            out.append((text, k))
        elif len(items) < SAME_WARNING_FILES:
            out += [(f"{f}: {text}" if what == "file" else f"at {f} {unit}: {text}", k)
                    for f in items]
        elif what == "file":
            out.append((f"{text} ({len(items)} files: {items[0]}, {items[1]}, ...)", k))
        else:
            out.append((f"at {', '.join(items)} {unit}: {text}", k))
    return out


def said_once(warnings: list[str]) -> list[str]:
    """The warnings' sentences as a person reads them: `collapse_warnings`'s texts.

    Parameters
    ----------
    warnings : list of str

    Returns
    -------
    list of str
    """
    return [w for w, _k in collapse_warnings(list(warnings))]
