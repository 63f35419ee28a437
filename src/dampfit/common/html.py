"""The one HTML report layer: every report dampfit writes (fit, diagnosis, acceptance, fleet,
vehicle) is a :func:`page` of titled sections and embedded figures, written by
:func:`write_report` as ``report.html`` with the PNGs beside it.

The figures are embedded in the page (base64), so ``report.html`` alone is the whole report;
the PNGs beside it are for slides and documents.  The building blocks (:func:`table`,
:func:`notes`, :func:`figure`) escape every text they are given: a file or test name with
``<`` or ``&`` in it cannot break the page.
"""
from __future__ import annotations

import base64
import html as _html
from pathlib import Path

from dampfit.common.output import OutputExistsError, atomic_write

CSS = """body{font-family:system-ui,sans-serif;margin:2em;max-width:1200px;color:#222}
table{border-collapse:collapse;margin:1em 0;font-size:13px}td,th{border:1px solid #ccc;
padding:3px 8px;text-align:left}th{background:#f0f0f0}td.n{text-align:right}
.warn{background:#fff4e0;border-left:4px solid #e90;padding:.5em 1em;margin:.3em 0}
.note{background:#eef4ff;border-left:4px solid #48c;padding:.5em 1em;margin:.3em 0}
pre{background:#f7f7f7;padding:1em;overflow-x:auto;font-size:12px}
img{max-width:100%;border:1px solid #eee;margin:.5em 0}h2{border-bottom:1px solid #ddd}"""


def esc(text) -> str:
    """Escape a text for HTML.

    Parameters
    ----------
    text : object
        Anything; it is turned into text with ``str``.

    Returns
    -------
    str
        The text with ``<``, ``>``, ``&`` and quotes escaped.
    """
    return _html.escape(str(text))


def table(rows, head, raw: bool = False) -> str:
    """An HTML table.

    Parameters
    ----------
    rows : iterable of sequences
        The cells, row by row (any objects; shown with ``str``).
    head : sequence
        The column headings.
    raw : bool
        The cells are HTML already (not escaped); the headings are escaped anyway.

    Returns
    -------
    str
        ``<table>…</table>``.
    """
    cell = (lambda c: str(c)) if raw else esc

    def td(c) -> str:
        # words read from the left, numbers line up on the right
        t = str(c).lstrip()
        words = bool(t) and not (t[0].isdigit() or t[0] in "+-.")
        return f"<td>{cell(c)}</td>" if words or not t else f"<td class='n'>{cell(c)}</td>"

    h = "".join(f"<th>{esc(c)}</th>" for c in head)
    body = "".join("<tr>" + "".join(td(c) for c in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{h}</tr></thead><tbody>{body}</tbody></table>"


def notes(items, kind: str = "warn") -> str:
    """Boxed sentences, one box each, escaped.

    Parameters
    ----------
    items : iterable of str
        The sentences (warnings or remarks).
    kind : str
        The box style: ``"warn"`` (orange, warnings) or ``"note"`` (blue, remarks).

    Returns
    -------
    str
        One ``<div>`` per item.
    """
    return "".join(f"<div class='{kind}'>{esc(w)}</div>" for w in items)


def bullets(items, raw: bool = False) -> str:
    """An unordered list of the items.

    Parameters
    ----------
    items : iterable
        The entries (shown with ``str``).
    raw : bool
        The entries are HTML already and are not escaped.

    Returns
    -------
    str
        ``<ul>…</ul>``.
    """
    cell = (lambda c: str(c)) if raw else esc
    return "<ul>" + "".join(f"<li>{cell(i)}</li>" for i in items) + "</ul>"


def preformatted(text: str) -> str:
    """A text report kept as it prints (fixed width), escaped.

    Parameters
    ----------
    text : str
        The text, line breaks and spacing kept.

    Returns
    -------
    str
        ``<pre>…</pre>``.
    """
    return f"<pre>{esc(text)}</pre>"


def figure(name: str, png: bytes, caption: str | None = None) -> str:
    """A PNG embedded in the page (base64 data URI) with its caption.

    Parameters
    ----------
    name : str
        The file name of the figure (the image's ``alt`` text).
    png : bytes
        The PNG image.
    caption : str, optional
        The caption; the file name when not given.

    Returns
    -------
    str
        ``<figure>…</figure>``.
    """
    b64 = base64.b64encode(png).decode()
    return (f"<figure><img alt='{esc(name)}' src='data:image/png;base64,{b64}'>"
            f"<figcaption>{esc(caption or name)}</figcaption></figure>")


def page(title: str, sections, figures: dict[str, bytes] | None = None,
         figures_heading: str = "Figures") -> str:
    """The whole HTML page of a report.

    Parameters
    ----------
    title : str
        The page title and its first heading.
    sections : sequence of (str, str)
        (heading, HTML body) pairs, in order; a heading of ``""`` adds the body without one.
    figures : dict of str to bytes, optional
        PNG files by name, embedded after the sections under ``figures_heading``.
    figures_heading : str
        The heading above the figures.

    Returns
    -------
    str
        A complete HTML document (UTF-8, the style sheet inline).
    """
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>{esc(title)}</title>"
             f"<style>{CSS}</style></head><body><h1>{esc(title)}</h1>"]
    for head, body in sections:
        parts.append((f"<h2>{esc(head)}</h2>" if head else "") + body)
    if figures:
        parts.append(f"<h2>{esc(figures_heading)}</h2>")
        parts += [figure(n, b) for n, b in figures.items()]
    parts.append("</body></html>")
    return "\n".join(parts)


def write_report(folder, title: str, sections, figures: dict[str, bytes] | None = None,
                 force: bool = False, figures_heading: str = "Figures") -> Path:
    """Write ``folder/report.html`` (see :func:`page`) with each figure as a PNG beside it.

    The folder (and its parents) are made if missing.  An existing ``report.html`` is refused
    unless ``force``; every file is written atomically, the page last, so a page on disk always
    has its figures.  Other files in the folder are left alone (a report may go into a folder
    that holds other work); PNGs of the same names are overwritten.

    Parameters
    ----------
    folder : str or pathlib.Path
        The report folder.
    title, sections, figures, figures_heading
        As for :func:`page`; ``figures`` are also written as files named by their keys.
    force : bool
        Overwrite an existing ``report.html``.

    Returns
    -------
    pathlib.Path
        The path of ``report.html``.

    Raises
    ------
    OutputExistsError
        ``report.html`` exists and ``force`` is false.
    NotADirectoryError
        ``folder`` is a file.
    """
    folder = Path(folder)
    target = folder / "report.html"
    if target.exists() and not force:
        raise OutputExistsError(f"{target}: exists already; use --force to overwrite it")
    if folder.exists() and not folder.is_dir():
        raise NotADirectoryError(f"{folder}: is a file, not a folder")
    folder.mkdir(parents=True, exist_ok=True)
    figures = figures or {}
    for name, data in figures.items():
        atomic_write(folder / name, data, force=True)
    return atomic_write(target, page(title, sections, figures, figures_heading), force=True)
