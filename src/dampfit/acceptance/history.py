"""A damper's history: every fit of a serial number kept in a real database.

The store is an SQLite file (the standard library's ``sqlite3``), a schema a person can query:

``meta``
    ``key``, ``value``: the schema version (``schema_version``) and when the store was made.
``records``
    One row per result: ``id``, ``serial``, ``lot``, ``time`` (ISO 8601, UTC), ``command``
    (``fit``, ...), ``campaign_digest`` (SHA-256 over the data files' own SHA-256), ``model``,
    ``nrmse`` (dimensionless), ``verdict`` (an acceptance's ``pass``/``fail``, else null),
    ``tool_version`` and ``card`` (the card's JSON).  Indexed by (serial, time) and (lot, time).
``params``
    One row per parameter of a record: ``record_id``, ``name``, ``value``, ``stderr``, ``unit``
    (SI).

A record is written in one transaction (all its rows or none).  Two processes may write at
once: the file is in write-ahead-log mode and a writer waits up to ``TIMEOUT_S`` for the
other's transaction to end, so nothing is lost.  A store of another schema version is refused
with a message saying which (there is one version so far; a later one will migrate it).

**A server database** for a lab with several benches: a PostgreSQL URL
(``postgresql://user@host/dbname``, or ``postgresql:///dbname?host=/run/postgresql``) in
place of the file, through psycopg, with the same tables (``id`` a ``BIGSERIAL``, the reals
``DOUBLE PRECISION``); the schema is made under an advisory lock, so that two benches
starting at once do not race, and the server's own transactions keep two writers apart.

What writes records: ``dampfit fit``, ``diagnose`` (the final model's fit), ``accept`` (the
verdict, and the card's parameters with ``--card``) with ``--serial``/``--store``, and
``dampfit batch --store`` (every damper processed, after :func:`drift_flags` compared it with
its last record).  ``dampfit history --lot`` adds the lot's drift (:func:`lot_drift`).
"""
from __future__ import annotations

import datetime as _dt
import hashlib
import json
import sqlite3
from dataclasses import dataclass, field
from pathlib import Path

from dampfit.common.errors import InputError

SCHEMA_VERSION = 1
TIMEOUT_S = 60.0
DEFAULT_STORE = "dampfit-history.sqlite"

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS records (
    id INTEGER PRIMARY KEY,
    serial TEXT NOT NULL,
    lot TEXT,
    time TEXT NOT NULL,
    command TEXT NOT NULL,
    campaign_digest TEXT,
    model TEXT,
    nrmse REAL,
    verdict TEXT,
    tool_version TEXT,
    card TEXT
);
CREATE TABLE IF NOT EXISTS params (
    record_id INTEGER NOT NULL REFERENCES records(id) ON DELETE CASCADE,
    name TEXT NOT NULL,
    value REAL,
    stderr REAL,
    unit TEXT,
    PRIMARY KEY (record_id, name)
);
CREATE INDEX IF NOT EXISTS records_serial_time ON records (serial, time);
CREATE INDEX IF NOT EXISTS records_lot_time ON records (lot, time);
"""
# the same schema in PostgreSQL (its REAL is single precision; ids from a sequence)
_SCHEMA_PG = (_SCHEMA.replace("id INTEGER PRIMARY KEY", "id BIGSERIAL PRIMARY KEY")
              .replace("record_id INTEGER", "record_id BIGINT").replace(" REAL", " DOUBLE PRECISION"))
_PG_LOCK = 4142_0041   # the advisory lock the schema is made under


class StoreError(InputError):
    """A store that cannot be used (another schema version, a URL not supported, not a
    database); the message names it."""


@dataclass
class Record:
    """One result of a damper kept in the store.

    Attributes
    ----------
    serial : str
        The damper's serial number.
    time : str
        When it was recorded (ISO 8601, UTC).
    command : str
        What made it (``fit``, ``diagnose``, ``accept``, ``batch``).
    model : str or None
        The model fitted.
    params : dict
        Name -> ``{"value", "stderr", "unit"}`` (SI).
    campaign_digest : str or None
        SHA-256 over the data files' own SHA-256.
    nrmse : float or None
        The fit's NRMSE (dimensionless).
    verdict : str or None
        An acceptance's verdict.
    lot : str or None
        The lot it belongs to.
    tool_version : str or None
        The dampfit that wrote it.
    id : int or None
        Its row in ``records``.
    """

    serial: str
    time: str
    command: str
    model: str | None = None
    params: dict = field(default_factory=dict)
    campaign_digest: str | None = None
    nrmse: float | None = None
    verdict: str | None = None
    lot: str | None = None
    tool_version: str | None = None
    id: int | None = None

    def to_dict(self) -> dict:
        """The record as JSON.

        Returns
        -------
        dict
        """
        return dict(self.__dict__)


def digest_of(paths) -> str:
    """SHA-256 over the SHA-256 of every data file under ``paths`` (sorted by path).

    Parameters
    ----------
    paths : iterable of str or pathlib.Path
        Files or folders.

    Returns
    -------
    str
        The hex digest.
    """
    h = hashlib.sha256()
    files = []
    for p in map(Path, paths):
        files += [p] if p.is_file() else sorted(x for x in p.rglob("*") if x.is_file())
    for f in sorted(files):
        h.update(hashlib.sha256(f.read_bytes()).hexdigest().encode())
    return h.hexdigest()


class Store:
    """The history store (module docstring).

    Parameters
    ----------
    where : str or pathlib.Path
        An SQLite file (made when missing), or a PostgreSQL URL (``postgresql://...``).

    Raises
    ------
    StoreError
        A URL of another database, a server that cannot be reached, a file that is no SQLite
        database, a store of another schema version.
    """

    def __init__(self, where) -> None:
        text = str(where)
        self.pg = text.startswith(("postgresql://", "postgres://"))
        if "://" in text and not self.pg:
            raise StoreError(f"{text}: a database by URL must be PostgreSQL "
                             "(postgresql://...); or give an SQLite file")
        self.path = text if self.pg else Path(text)
        self._q = "%s" if self.pg else "?"
        if self.pg:
            try:
                import psycopg
            except ImportError:  # pragma: no cover - a dependency of dampfit
                raise StoreError(f"{text}: a PostgreSQL store needs psycopg "
                                 "(pip install 'psycopg[binary]')") from None
            try:
                self.con = psycopg.connect(text, autocommit=True, connect_timeout=10)
            except psycopg.Error as exc:
                raise StoreError(f"{text}: cannot reach the PostgreSQL server "
                                 f"({str(exc).strip().splitlines()[0]})") from None
            self._init()
            return
        try:
            self.con = sqlite3.connect(self.path, timeout=TIMEOUT_S, isolation_level=None)
            self.con.execute("PRAGMA journal_mode=WAL")
            self.con.execute("PRAGMA foreign_keys=ON")
            self._init()
        except sqlite3.DatabaseError as exc:
            raise StoreError(f"{self.path}: not a dampfit history store ({exc})") from None

    def _sql(self, text: str) -> str:
        return text.replace("?", self._q)

    def _begin(self) -> None:
        self.con.execute("BEGIN" if self.pg else "BEGIN IMMEDIATE")

    def _init(self) -> None:
        con = self.con
        self._begin()
        try:
            if self.pg:
                con.execute(f"SELECT pg_advisory_xact_lock({_PG_LOCK})")
            for stmt in filter(str.strip, (_SCHEMA_PG if self.pg else _SCHEMA).split(";")):
                con.execute(stmt)
            row = con.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()
            if row is None:
                now = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
                con.execute(self._sql("INSERT INTO meta VALUES ('schema_version', ?), "
                                      "('created', ?)"), (str(SCHEMA_VERSION), now))
            elif row[0] != str(SCHEMA_VERSION):
                raise StoreError(f"{self.path}: a history store of schema version {row[0]}; "
                                 f"this dampfit reads and writes version {SCHEMA_VERSION} "
                                 "(use the dampfit that wrote it, or a newer one to migrate)")
            con.execute("COMMIT")
        except BaseException:
            con.execute("ROLLBACK")
            raise

    def close(self) -> None:
        """Close the connection."""
        self.con.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def add(self, record: Record, card: str | None = None) -> int:
        """Write a record and its parameters in one transaction.

        Parameters
        ----------
        record : Record
            The record (its ``time`` defaults to now when empty).
        card : str, optional
            The card's JSON, kept with it.

        Returns
        -------
        int
            Its id.
        """
        from dampfit.common.version import tool_version

        t = record.time or _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
        con = self.con
        self._begin()
        try:
            cur = con.execute(self._sql(
                "INSERT INTO records (serial, lot, time, command, campaign_digest, model, "
                "nrmse, verdict, tool_version, card) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)"
                + (" RETURNING id" if self.pg else "")),
                (record.serial, record.lot, t, record.command, record.campaign_digest,
                 record.model, record.nrmse, record.verdict,
                 record.tool_version or tool_version(), card))
            rid = cur.fetchone()[0] if self.pg else cur.lastrowid
            rows = [(rid, n, p.get("value"), p.get("stderr"), p.get("unit"))
                    for n, p in record.params.items()]
            if rows:
                sql = self._sql("INSERT INTO params VALUES (?, ?, ?, ?, ?)")
                if self.pg:
                    with con.cursor() as c:
                        c.executemany(sql, rows)
                else:
                    con.executemany(sql, rows)
            con.execute("COMMIT")
        except BaseException:
            con.execute("ROLLBACK")
            raise
        return int(rid)

    def history(self, serial: str | None = None, lot: str | None = None) -> list[Record]:
        """A damper's (or a lot's) records in time order, with their parameters.

        Parameters
        ----------
        serial : str, optional
            The serial number.
        lot : str, optional
            The lot (instead of a serial).

        Returns
        -------
        list of Record
        """
        col, key = ("serial", serial) if serial is not None else ("lot", lot)
        rows = self.con.execute(self._sql(
            f"SELECT id, serial, time, command, model, campaign_digest, nrmse, verdict, lot, "
            f"tool_version FROM records WHERE {col} = ? ORDER BY time, id"), (key,)).fetchall()
        out = {r[0]: Record(serial=r[1], time=r[2], command=r[3], model=r[4],
                            campaign_digest=r[5], nrmse=r[6], verdict=r[7], lot=r[8],
                            tool_version=r[9], id=r[0]) for r in rows}
        if out:
            q = self.con.execute(self._sql(
                f"SELECT p.record_id, p.name, p.value, p.stderr, p.unit FROM params p JOIN "
                f"records r ON r.id = p.record_id WHERE r.{col} = ?"), (key,)).fetchall()
            for rid, name, value, stderr, unit in q:
                out[rid].params[name] = {"value": value, "stderr": stderr, "unit": unit}
        return list(out.values())

    def last(self, serial: str) -> Record | None:
        """A damper's latest record (None: none yet).

        Parameters
        ----------
        serial : str
            The serial number.

        Returns
        -------
        Record or None
        """
        recs = self.history(serial)
        return recs[-1] if recs else None

    def count(self) -> int:
        """The number of records.

        Returns
        -------
        int
        """
        return int(self.con.execute("SELECT COUNT(*) FROM records").fetchone()[0])


def record_of_fit(serial: str, res, data_paths, command: str = "fit",
                  lot: str | None = None) -> Record:
    """The record of a fit.

    Parameters
    ----------
    serial : str
        The damper's serial number.
    res : FitResult
        The fit.
    data_paths : iterable
        The data fitted (for the campaign digest).
    command : str
        What made it.
    lot : str, optional
        Its lot.

    Returns
    -------
    Record
    """
    params = {n: {"value": float(v), "stderr": res.stderr.get(n),
                  "unit": res.model.params[n].unit if n in res.model.params else None}
              for n, v in res.values.items()}
    return Record(serial=serial, time="", command=command, model=res.model.name, params=params,
                  campaign_digest=digest_of(data_paths),
                  nrmse=float(res.metrics["nrmse"]), lot=lot)


def record_of_acceptance(serial: str, acc, data_paths, card=None,
                         lot: str | None = None) -> Record:
    """The record of an acceptance: its verdict, and the card's parameters when one was given.

    Parameters
    ----------
    serial : str
        The damper's serial number.
    acc : Acceptance
        The verdict (:func:`dampfit.acceptance.verdict.accept`).
    data_paths : iterable
        The data judged (for the campaign digest).
    card : Card, optional
        The card judged beside the tests.
    lot : str, optional
        Its lot.

    Returns
    -------
    Record
    """
    params = {} if card is None else {
        n: {"value": float(r["value"]), "stderr": r.get("stderr"), "unit": r.get("unit")}
        for n, r in card.params.items()}
    nrmse = None
    if card is not None:
        nrmse = (card.provenance.get("fit") or {}).get("nrmse")
    return Record(serial=serial, time="", command="accept",
                  model=None if card is None else card.model, params=params,
                  campaign_digest=digest_of(data_paths), nrmse=nrmse, verdict=acc.verdict,
                  lot=lot)


def record_of_row(row: dict, model, data_path, lot: str | None = None) -> Record:
    """The record of one damper of a batch (a fleet table row).

    Parameters
    ----------
    row : dict
        The damper's row (``serial``, ``verdict``, ``nrmse``, each fitted parameter and its
        ``_stderr``).
    model : DamperModel
        The model fitted (the parameters' units).
    data_path : str or pathlib.Path
        The damper's campaign.
    lot : str, optional
        The lot.

    Returns
    -------
    Record
    """
    params = {n: {"value": float(row[n]), "stderr": row.get(f"{n}_stderr"),
                  "unit": model.params[n].unit}
              for n in model.params.names() if row.get(n) is not None}
    return Record(serial=row["serial"], time="", command="batch", model=model.name,
                  params=params, campaign_digest=digest_of([data_path]),
                  nrmse=row.get("nrmse"), verdict=row.get("verdict"), lot=lot)


def drift_flags(rows: list[dict], last: dict, names: list[str]) -> dict:
    """Which dampers moved more than the lot's scatter since their last record.

    For each fitted parameter p, the lot's scatter is the sample standard deviation of p over
    the rows (three dampers at least); a damper is flagged for p when its change since its
    last record exceeds that scatter and twice the change's own uncertainty (the two
    records' standard errors combined), so that neither the lot's spread nor the fits'
    noise reads as a drift.

    Parameters
    ----------
    rows : list of dict
        The batch's rows (``serial``, each parameter and its ``_stderr``).
    last : dict
        Serial -> its previous :class:`Record` (dampers without one are left out).
    names : list of str
        The parameters compared.

    Returns
    -------
    dict
        Serial -> ``{"drift": text, "drifted": bool, "moves": [{param, before, after,
        change_pct, lot_scatter, sigmas}]}`` for every damper with a previous record.
    """
    import numpy as np

    scatter = {}
    for n in names:
        vals = [r[n] for r in rows if r.get(n) is not None]
        scatter[n] = float(np.std(vals, ddof=1)) if len(vals) >= 3 else None
    out = {}
    for r in rows:
        prev = last.get(r["serial"])
        if prev is None:
            continue
        moves = []
        for n in names:
            if r.get(n) is None or n not in prev.params or prev.params[n]["value"] is None:
                continue
            before, after = prev.params[n]["value"], float(r[n])
            d = after - before
            se = [x for x in (prev.params[n].get("stderr"), r.get(f"{n}_stderr"))
                  if x is not None]
            u = float(np.hypot(*se)) if len(se) == 2 else (se[0] if se else 0.0)
            sc = scatter[n]
            flagged = sc is not None and abs(d) > sc and abs(d) > 2.0 * u
            moves.append({"param": n, "before": before, "after": after,
                          "change_pct": 100.0 * d / before if before else None,
                          "lot_scatter": sc, "sigmas": abs(d) / sc if sc else None,
                          "flagged": bool(flagged)})
        bad = [m for m in moves if m["flagged"]]
        text = "; ".join(f"{m['param']} {m['change_pct']:+.1f} % since {prev.time[:10]} "
                         f"({m['sigmas']:.1f} x the lot's scatter)" for m in bad)
        out[r["serial"]] = {"drift": text, "drifted": bool(bad), "moves": moves}
    return out


@dataclass
class LotDrift:
    """A lot's drift: each damper's key parameters at its first and its last record.

    Attributes
    ----------
    lot : str
        The lot.
    names : list of str
        The parameters followed.
    dampers : list of dict
        Per serial: ``serial``, ``first`` and ``last`` (times), ``records``, and per parameter
        ``changes[name] = {"first", "last", "change_pct"}``.
    mean_change_pct : dict
        Per parameter: the lot's mean change [%] over the dampers with two records or more.
    """

    lot: str
    names: list
    dampers: list
    mean_change_pct: dict

    def to_dict(self) -> dict:
        """The drift as JSON.

        Returns
        -------
        dict
        """
        return dict(self.__dict__)

    def report(self) -> str:
        """The drift table: per damper its first and last date and each parameter's change.

        Returns
        -------
        str
        """
        out = [f"drift of lot {self.lot}: first to last record of each damper [%]",
               f"{'serial':<16} {'first':<11} {'last':<11} {'n':>3}  "
               + "  ".join(f"{n:>14}" for n in self.names)]
        for d in self.dampers:
            cells = []
            for n in self.names:
                c = d["changes"].get(n)
                cells.append(f"{'-':>14}" if c is None or c["change_pct"] is None
                             else f"{c['change_pct']:+14.2f}")
            out.append(f"{d['serial'][:16]:<16} {d['first'][:10]:<11} {d['last'][:10]:<11} "
                       f"{d['records']:>3}  " + "  ".join(cells))
        out.append(f"{'lot mean':<16} {'':<11} {'':<11} {'':>3}  " + "  ".join(
            f"{'-':>14}" if self.mean_change_pct.get(n) is None
            else f"{self.mean_change_pct[n]:+14.2f}" for n in self.names))
        return "\n".join(out)


def lot_drift(records: list[Record], lot: str, names: list[str] | None = None) -> LotDrift:
    """A lot's drift from its records (:meth:`Store.history` with ``lot``).

    Parameters
    ----------
    records : list of Record
        The lot's records, in time order.
    lot : str
        The lot.
    names : list of str, optional
        The parameters followed (default those of the first record, at most six).

    Returns
    -------
    LotDrift
    """
    names = names or (list(records[0].params)[:6] if records else [])
    by: dict[str, list[Record]] = {}
    for r in records:
        by.setdefault(r.serial, []).append(r)
    rows, sums = [], {n: [] for n in names}
    for serial in sorted(by):
        rs = by[serial]
        a, b = rs[0], rs[-1]
        ch = {}
        for n in names:
            if n in a.params and n in b.params and a.params[n]["value"] is not None:
                v0, v1 = a.params[n]["value"], b.params[n]["value"]
                pct = 100.0 * (v1 - v0) / v0 if v0 else None
                ch[n] = {"first": v0, "last": v1, "change_pct": pct}
                if len(rs) >= 2 and pct is not None:
                    sums[n].append(pct)
        rows.append({"serial": serial, "first": a.time, "last": b.time, "records": len(rs),
                     "changes": ch})
    mean = {n: (sum(v) / len(v) if v else None) for n, v in sums.items()}
    return LotDrift(lot=lot, names=names, dampers=rows, mean_change_pct=mean)


def history_text(records: list[Record], names: list[str] | None = None) -> str:
    """A damper's records as a table: time, command, model, NRMSE and the key parameters.

    Parameters
    ----------
    records : list of Record
    names : list of str, optional
        The parameters shown (default those of the first record, at most six).

    Returns
    -------
    str
    """
    if not records:
        return "no record"
    names = names or list(records[0].params)[:6]
    head = f"{'time':<25} {'command':<9} {'model':<18} {'NRMSE':>7}  " + "  ".join(
        f"{n:>14}" for n in names)
    out = [head]
    for r in records:
        vals = "  ".join(f"{r.params[n]['value']:14.5g}" if n in r.params else f"{'-':>14}"
                         for n in names)
        nr = "-" if r.nrmse is None else f"{100 * r.nrmse:6.2f}%"
        out.append(f"{r.time:<25} {r.command:<9} {(r.model or '-')[:18]:<18} {nr:>7}  {vals}")
    return "\n".join(out)


def history_json(records: list[Record]) -> str:
    """The records as a JSON document.

    Parameters
    ----------
    records : list of Record

    Returns
    -------
    str
    """
    return json.dumps({"records": [r.to_dict() for r in records]}, indent=2)
