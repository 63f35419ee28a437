"""Plan files: human-editable TOML with the unit in every key.

```toml
[plan]
name = "my-campaign"
sample_rate_hz = 1000
pause_s = 5
description = "..."

[[test]]
name = "small-10mms"
amplitude_mm = 2.5        # any two of amplitude_mm, frequency_hz, velocity_mms
velocity_mms = 10
cycles = 3                # evaluated cycles
ramp_cycles = 1           # ramp-in and ramp-out, each
settle_cycles = 1
mean_mm = 0
exposes = ["asymmetry"]
group = "small-stroke ladder"
```

``save`` writes the two quantities the test was defined by, so ``load(save(plan)) == plan``.
Errors name the file, the test and the key.
"""
from __future__ import annotations

from pathlib import Path

import tomli_w

from dampfit.common import tomlcheck
from dampfit.common.output import atomic_write

from dampfit.bench.plan import Cycle, Plan, PlanError, TestSpec

PLAN_KEYS = {"name", "sample_rate_hz", "pause_s", "description", "source"}
TEST_KEYS = {"name", "amplitude_mm", "frequency_hz", "velocity_mms", "cycles", "ramp_cycles",
             "settle_cycles", "mean_mm", "exposes", "group", "note"}


class PlanFileError(PlanError):
    """A plan file that cannot be read: the message names the file, the table and the key."""
    pass


def _num(where: str, key: str, value, integer: bool = False):
    return tomlcheck.number(value, where, key, PlanFileError, integer=integer)


def _check_keys(table: dict, allowed: set[str], message: str) -> None:
    """Refuse a key that is not in ``allowed``; ``message`` has a {!r} for the key."""
    bad = set(table) - allowed
    if bad:
        raise PlanFileError(message.format(sorted(bad)[0]) + "; allowed: "
                            + ", ".join(sorted(allowed)))


def plan_from_dict(doc: dict, where: str = "plan") -> Plan:
    """A plan from the parsed TOML of a plan file (units in the key names).

    Parameters
    ----------
    doc : dict
        ``{"plan": {name, sample_rate_hz, pause_s, description, source}, "test": [...]}``, each
        test with two of ``amplitude_mm``, ``frequency_hz``, ``velocity_mms`` and optional
        ``cycles``, ``ramp_cycles``, ``settle_cycles``, ``mean_mm``, ``exposes``, ``group``,
        ``note``.
    where : str
        What to name in error messages (the file).

    Returns
    -------
    Plan
        In SI units.

    Raises
    ------
    PlanFileError
        On an unknown key, a value of the wrong type or a non-finite number.
    """
    if not isinstance(doc, dict):
        raise PlanFileError(f"{where}: expected a table")
    unknown = set(doc) - {"plan", "test"}
    if unknown:
        raise PlanFileError(f"{where}: unknown top-level key(s) {', '.join(sorted(unknown))}; "
                            "expected [plan] and [[test]]")
    head = doc.get("plan", {})
    if not isinstance(head, dict):
        raise PlanFileError(f"{where}: [plan] must be a table")
    _check_keys(head, PLAN_KEYS, f"{where}: unknown key {{!r}} in [plan]")
    rows = doc.get("test")
    if not rows or not isinstance(rows, list):
        raise PlanFileError(f"{where}: no [[test]] entries")
    tests = []
    for i, row in enumerate(rows, 1):
        tw = f"{where}: test {i}" + (f" ({row.get('name')!r})" if isinstance(row, dict)
                                     and "name" in row else "")
        if not isinstance(row, dict):
            raise PlanFileError(f"{tw}: must be a table")
        _check_keys(row, TEST_KEYS, f"{tw}: unknown key {{!r}}")
        if "name" not in row or not isinstance(row["name"], str) or not row["name"]:
            raise PlanFileError(f"{tw}: needs a name")
        a = row.get("amplitude_mm")
        f = row.get("frequency_hz")
        v = row.get("velocity_mms")
        a = None if a is None else _num(tw, "amplitude_mm", a)
        f = None if f is None else _num(tw, "frequency_hz", f)
        v = None if v is None else _num(tw, "velocity_mms", v)
        try:
            cyc = Cycle.of(None if a is None else a * 1e-3, f, None if v is None else v * 1e-3,
                           where=tw)
        except PlanError as exc:
            raise PlanFileError(str(exc).replace("amplitude", "amplitude_mm")
                                .replace("frequency", "frequency_hz")
                                .replace("velocity", "velocity_mms")) from None
        exposes = row.get("exposes", [])
        if not (isinstance(exposes, list) and all(isinstance(e, str) for e in exposes)):
            raise PlanFileError(f"{tw}: exposes must be a list of effect names")
        try:
            tests.append(TestSpec(
                name=row["name"], cycle=cyc,
                cycles=_num(tw, "cycles", row.get("cycles", 3), integer=True),
                ramp_cycles=_num(tw, "ramp_cycles", row.get("ramp_cycles", 1.0)),
                settle_cycles=_num(tw, "settle_cycles", row.get("settle_cycles", 1), integer=True),
                mean=_num(tw, "mean_mm", row.get("mean_mm", 0.0)) * 1e-3,
                exposes=tuple(exposes), group=str(row.get("group", "")),
                note=str(row.get("note", ""))))
        except PlanFileError:
            raise
        except PlanError as exc:
            raise PlanFileError(f"{where}: {exc}") from None
    try:
        return Plan(name=str(head.get("name", Path(where).stem)), tests=tuple(tests),
                    pause=_num(where, "pause_s", head.get("pause_s", 5.0)),
                    sample_rate=_num(where, "sample_rate_hz", head.get("sample_rate_hz", 1000.0)),
                    description=str(head.get("description", "")),
                    source=str(head.get("source", "")))
    except PlanFileError:
        raise
    except PlanError as exc:
        raise PlanFileError(f"{where}: {exc}") from None


def _user(v: float) -> float:
    """A value converted back to user units, rid of the conversion's last-digit noise
    (12 significant digits), so that it parses back to the same SI double."""
    return float(f"{v:.12g}")


def plan_to_dict(plan: Plan) -> dict:
    """The plan as a plan file's document: each test with the two quantities it was defined by.

    Parameters
    ----------
    plan : Plan
        The plan.

    Returns
    -------
    dict
        ``{"plan": {...}, "test": [...]}`` in the file's units (mm, Hz, mm/s), 12 significant
        digits, so that it parses back to the same plan.
    """
    head = {"name": plan.name, "sample_rate_hz": plan.sample_rate, "pause_s": plan.pause}
    if plan.description:
        head["description"] = plan.description
    if plan.source:
        head["source"] = plan.source
    rows = []
    for t in plan.tests:
        row = {"name": t.name}
        c = t.cycle
        for q in c.defined_by:
            row[{"amplitude": "amplitude_mm", "frequency": "frequency_hz",
                 "velocity": "velocity_mms"}[q]] = _user({
                "amplitude": c.amplitude * 1e3, "frequency": c.frequency,
                "velocity": c.velocity * 1e3}[q])
        row.update(cycles=t.cycles, ramp_cycles=t.ramp_cycles, settle_cycles=t.settle_cycles,
                   mean_mm=_user(t.mean * 1e3))
        if t.exposes:
            row["exposes"] = list(t.exposes)
        if t.group:
            row["group"] = t.group
        if t.note:
            row["note"] = t.note
        rows.append(row)
    return {"plan": head, "test": rows}


def load_plan(path: str | Path) -> Plan:
    """Read a TOML plan file.

    Parameters
    ----------
    path : str or Path
        The plan file.

    Returns
    -------
    Plan

    Raises
    ------
    PlanFileError
        For a missing file, one that is not UTF-8 or not TOML, or a bad plan.
    """
    doc = tomlcheck.read(path, PlanFileError, "plan file")
    return plan_from_dict(doc, where=str(path))


def dumps_plan(plan: Plan) -> str:
    """The plan as TOML text, with a header comment on its units.

    Parameters
    ----------
    plan : Plan
        The plan.

    Returns
    -------
    str
    """
    header = (f"# dampfit plan file: {plan.name}\n# units are in the key names; give any two of "
              "amplitude_mm, frequency_hz, velocity_mms per test\n")
    return header + tomli_w.dumps(plan_to_dict(plan))


def save_plan(plan: Plan, path: str | Path, force: bool = False) -> Path:
    """Write the plan as a TOML plan file, atomically.

    Parameters
    ----------
    plan : Plan
        The plan.
    path : str or Path
        Output file (``plan --save``).
    force : bool
        Overwrite an existing file.

    Returns
    -------
    Path
        The path written.
    """
    return atomic_write(path, dumps_plan(plan), force=force)
