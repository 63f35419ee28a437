r"""The test rig's own share of a measurement, calibrated on a rigid dummy and taken out of a
campaign (``dampfit calibrate``, ``--rig RIG.toml``).

**What the rig adds.**  The actuator's LVDT measures the damper's stroke plus the rig's own
deflection under the force (frame, fixtures, load cell: a spring k_rig in series with the
damper); the load cell sees the damper's force plus the inertial force of the mass between
it and the damper, m ẍ; its channel lags the displacement channel by a delay τ:

.. math:: x_{\mathrm{LVDT}} = x_d + F/k_{\mathrm{rig}}, \qquad
          F_{\mathrm{meas}}(t) = F(t - \tau) + m\,\ddot x_{\mathrm{LVDT}}(t - \tau) + f_0

A damper fitted to such a record takes the rig's spring for its own series stiffness (two
springs in series: 1/k = 1/k_d + 1/k_rig), the delay for a phase of its own and the mass for
an inertia of its own.

**Calibration** (:func:`calibrate`).  With a rigid dummy in place of the damper, x_d = 0 and
the dummy's force is the rig's spring force, so each sine run gives the first-harmonic ratio

.. math:: H(\omega) = \frac{\hat F}{\hat x} = (k_{\mathrm{rig}} - m\,\omega^2)\,e^{-i\omega\tau}

Runs at two or more frequencies fix k_rig [N/m], m [kg] and τ [s]: a weighted least-squares
fit of the complex ratios (``scipy.optimize.least_squares``), the standard errors from its
Jacobian scaled by the residual.  A rigid dummy dissipates nothing, so the phase is the
channel's delay (a damping of the rig would give the same phase, ω c against k ω τ: the
calibration states that it takes it for a delay).  A reference spring of known stiffness
instead of the dummy (``reference_stiffness``) checks the result: in series with the rig it
measures k_ref k_rig / (k_ref + k_rig).

**Correction** (:func:`correct_test`), before anything else reads the test: the force advanced
by τ, the inertial force m ẍ removed, the stroke less the rig's deflection (the force's
variation over k_rig: a constant force only shifts the stroke), velocity and acceleration
differentiated again from the corrected stroke.
"""
from __future__ import annotations

import datetime as _dt
import hashlib
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dampfit.bench.campaign import Excitation, Test
from dampfit.bench.record import IngestError

RIG_FILE_VERSION = 1
# a dummy's loss angle above this [deg] is no dummy: a damper (or a loose joint) dissipates
DUMMY_LOSS_DEG = 5.0
# the force's flat top: this share of a run's samples at its extreme values is a clipped force
CLIPPED_SHARE = 0.02


class RigError(IngestError):
    """A calibration that cannot be made from these runs, or a rig file that cannot be read."""


@dataclass
class Rig:
    """A rig's calibration (SI units).

    Attributes
    ----------
    stiffness : float
        k_rig [N/m], the rig's spring in series with the damper (inf: rigid).
    delay : float
        τ [s], the force channel's lag behind the displacement channel.
    moving_mass : float
        m [kg] between the load cell and the damper.
    stderr : dict
        Standard errors of ``stiffness``, ``delay`` and ``moving_mass`` (None when not
        estimated).
    runs : list of dict
        The runs it came from: ``file``, ``sha256``, ``frequency_hz``, ``amplitude_mm``,
        ``storage_n_per_m``, ``loss_n_per_m``, ``residual`` (relative misfit of the run).
    created : str
        ISO 8601 date of the calibration.
    reference : dict or None
        The reference spring's check: ``stiffness_n_per_m`` stated, ``measured_n_per_m`` in
        series with the rig, ``implied_n_per_m`` after the rig is taken out.
    source : str
        Where it was read from (a rig file), when it was.
    preprocessing : str
        What the rig's software does to every file it exports (the manifest's grammar:
        ``moving_average:N``, ``butterworth:ORDER:HZ``, ``zero_phase_butterworth:ORDER:HZ``,
        ``none``); empty when nothing is declared.  A file whose test matrix declares its own
        keeps that.
    """

    stiffness: float = math.inf
    delay: float = 0.0
    moving_mass: float = 0.0
    stderr: dict = field(default_factory=dict)
    runs: list = field(default_factory=list)
    created: str = ""
    reference: dict | None = None
    source: str = ""
    preprocessing: str = ""

    def to_dict(self) -> dict:
        """The calibration as it stands in the rig file and in a card's provenance.

        Returns
        -------
        dict
        """
        return {"rig_stiffness_n_per_m": self.stiffness, "channel_delay_s": self.delay,
                "moving_mass_kg": self.moving_mass,
                "stderr": {"rig_stiffness_n_per_m": self.stderr.get("stiffness"),
                           "channel_delay_s": self.stderr.get("delay"),
                           "moving_mass_kg": self.stderr.get("moving_mass")},
                "created": self.created, "runs": list(self.runs),
                "reference": self.reference, "source": self.source,
                "preprocessing": self.preprocessing or None}

    def describe(self) -> str:
        """One line: the three terms with their standard errors.

        Returns
        -------
        str
        """
        def pm(key, value, scale, unit, fmt):
            s = self.stderr.get(key)
            return (f"{value * scale:{fmt}}" + (f" +- {s * scale:{fmt}}" if s else "")
                    + f" {unit}")
        return (f"rig stiffness {pm('stiffness', self.stiffness, 1e-6, 'MN/m', '.4g')}, "
                f"channel delay {pm('delay', self.delay, 1e3, 'ms', '.3g')}, "
                f"moving mass {pm('moving_mass', self.moving_mass, 1.0, 'kg', '.3g')}")


# ---------------------------------------------------------------------------------------------
# the rig file (TOML)
# ---------------------------------------------------------------------------------------------
def _toml_value(v) -> str:
    if v is None:
        return '""'
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        v = float(v)
        return "inf" if math.isinf(v) else repr(v)
    s = str(v).replace("\\", "\\\\").replace('"', '\\"')
    return f'"{s}"'


def rig_text(rig: Rig) -> str:
    """The rig file's text (TOML).

    Parameters
    ----------
    rig : Rig
        The calibration.

    Returns
    -------
    str
    """
    se = rig.stderr
    lines = ["# dampfit rig calibration: the rig's own share of every measurement on it",
             "# (dampfit calibrate; used by --rig on every reading command)",
             f"version = {RIG_FILE_VERSION}",
             f"created = {_toml_value(rig.created)}",
             f"rig_stiffness_n_per_m = {_toml_value(rig.stiffness)}",
             f"rig_stiffness_stderr_n_per_m = {_toml_value(se.get('stiffness'))}",
             f"channel_delay_s = {_toml_value(rig.delay)}",
             f"channel_delay_stderr_s = {_toml_value(se.get('delay'))}",
             f"moving_mass_kg = {_toml_value(rig.moving_mass)}",
             f"moving_mass_stderr_kg = {_toml_value(se.get('moving_mass'))}",
             "# what the rig's software does to every file it exports (moving_average:N,",
             "# butterworth:ORDER:HZ, zero_phase_butterworth:ORDER:HZ, none; empty: not said)",
             f"preprocessing = {_toml_value(rig.preprocessing)}"]
    if rig.reference:
        lines += ["", "[reference]"]
        lines += [f"{k} = {_toml_value(v)}" for k, v in rig.reference.items()]
    for r in rig.runs:
        lines += ["", "[[runs]]"]
        lines += [f"{k} = {_toml_value(v)}" for k, v in r.items()]
    return "\n".join(lines) + "\n"


def save_rig(rig: Rig, path, force: bool = False) -> Path:
    """Write the rig file atomically (never over an existing one without ``force``).

    Parameters
    ----------
    rig : Rig
        The calibration.
    path : str or Path
        The rig file (``.toml``).
    force : bool
        Overwrite an existing file.

    Returns
    -------
    Path

    Raises
    ------
    RigError
        When the file exists and ``force`` is not given.
    """
    p = Path(path)
    if p.exists() and not force:
        raise RigError(f"{p}: exists (use --force to overwrite)")
    tmp = p.with_name(p.name + ".part")
    tmp.write_text(rig_text(rig), encoding="utf-8")
    tmp.replace(p)
    return p


def load_rig(path) -> Rig:
    """A rig file (TOML) read and checked.

    Parameters
    ----------
    path : str or Path
        The rig file.

    Returns
    -------
    Rig

    Raises
    ------
    RigError
        Naming the file and the key that is missing or wrong.
    """
    import tomllib

    p = Path(path)
    try:
        doc = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise RigError(f"{p}: no such rig file") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise RigError(f"{p}: not a rig file (TOML): {exc}") from None

    def num(key, lo, default=None):
        v = doc.get(key, default)
        if v is None or v == "":
            raise RigError(f"{p}: {key} is missing (expected a number)")
        try:
            v = float(v)
        except (TypeError, ValueError):
            raise RigError(f"{p}: {key} = {doc.get(key)!r}: expected a number") from None
        if not (v >= lo) or math.isnan(v):
            raise RigError(f"{p}: {key} = {v!r}: expected at least {lo:g}")
        return v

    def opt(key):
        v = doc.get(key)
        return None if v in (None, "") else float(v)

    k = num("rig_stiffness_n_per_m", 0.0)
    if k <= 0.0:
        raise RigError(f"{p}: rig_stiffness_n_per_m must be positive (inf: a rigid rig)")
    pre = str(doc.get("preprocessing", "") or "").strip()
    if pre:
        from dampfit.common.labfilter import LabFilter

        try:
            LabFilter.parse(pre)
        except ValueError as exc:
            raise RigError(f"{p}: preprocessing = {pre!r}: {exc}") from None
    return Rig(preprocessing=pre, stiffness=k, delay=num("channel_delay_s", -1.0, 0.0),
               moving_mass=num("moving_mass_kg", -1e9, 0.0),
               stderr={"stiffness": opt("rig_stiffness_stderr_n_per_m"),
                       "delay": opt("channel_delay_stderr_s"),
                       "moving_mass": opt("moving_mass_stderr_kg")},
               runs=list(doc.get("runs", [])), created=str(doc.get("created", "")),
               reference=doc.get("reference"), source=str(p))


# ---------------------------------------------------------------------------------------------
# calibration
# ---------------------------------------------------------------------------------------------
def first_harmonic(t: np.ndarray, y: np.ndarray, f: float) -> complex:
    """The first-harmonic phasor of y at f [Hz] over whole cycles (least squares on
    [cos, sin, 1, t]: a drift and an offset taken out): y ~ Re(Y e^{i w t}).

    Parameters
    ----------
    t, y : ndarray
        Time [s] and signal.
    f : float
        The frequency [Hz].

    Examples
    --------
    >>> import numpy as np
    >>> from dampfit.bench.rig import first_harmonic
    >>> t = np.arange(0.0, 2.0, 1e-3)
    >>> Y = first_harmonic(t, 3.0 * np.cos(2 * np.pi * 5.0 * t + 0.5), 5.0)
    >>> round(abs(Y), 6), round(float(np.angle(Y)), 6)
    (3.0, 0.5)
    """
    w = 2.0 * math.pi * f
    tt = t - t[0]
    A = np.column_stack([np.cos(w * tt), -np.sin(w * tt), np.ones_like(tt), tt])
    (a, b, _, _), *_ = np.linalg.lstsq(A, y, rcond=None)
    return complex(a, b)


def _file_hash(path: str) -> str | None:
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return None


def run_phasors(test: Test) -> dict:
    """A calibration run's first harmonics: the frequency, the displacement's and the
    force's phasors over its evaluated cycles, the ratio H = F / x and the relative misfit of
    one harmonic (a clipped or a nonlinear run shows there).

    Parameters
    ----------
    test : Test
        A conditioned sine run.

    Raises
    ------
    RigError
        A run with no nominal sine, or a clipped force (a flat top at its extremes).
    """
    if test.nominal is None:
        raise RigError(f"{test.source}: {test.name}: not a sine run (no frequency found)")
    s = test.steady()
    f = test.nominal.frequency
    tt, xx, fr = s.t, s.x, s.force
    # whole cycles from the middle of the evaluated window: a cycle at each end left out
    # when four or more are there (a smooth ramp reaches into a window judged steady by its
    # amplitude, and the moving mass is a part in a thousand of the force)
    ncyc = int(math.floor((tt[-1] - tt[0]) * f + 1e-9))
    if ncyc >= 4:
        mid = 0.5 * (tt[0] + tt[-1])
        half = 0.5 * (ncyc - 2) / f
        keep = (tt >= mid - half - 1e-12) & (tt <= mid + half + 1e-12)
        tt, xx, fr = tt[keep], xx[keep], fr[keep]
    X = first_harmonic(tt, xx, f)
    F = first_harmonic(tt, fr, f)
    span = float(fr.max() - fr.min())
    top = np.sum(fr >= fr.max() - 1e-6 * span) + np.sum(fr <= fr.min() + 1e-6 * span)
    if span > 0 and top > CLIPPED_SHARE * len(fr):
        raise RigError(f"{test.source}: {test.name}: the force is clipped ({int(top)} samples "
                       "at its extremes): the load cell or its amplifier saturated; run it at a "
                       "smaller stroke")
    w = 2.0 * math.pi * f
    fit = (F * np.exp(1j * w * (tt - tt[0]))).real
    resid = float(np.sqrt(np.mean((fr - fr.mean() - (fit - fit.mean())) ** 2))
                  / max(np.sqrt(np.mean((fit - fit.mean()) ** 2)), 1e-300))
    return {"frequency": f, "X": X, "F": F, "H": F / X if abs(X) > 0 else complex("nan"),
            "residual": resid}


def calibrate(tests: list[Test], reference_stiffness: float | None = None,
              created: str | None = None) -> Rig:
    r"""The rig's stiffness, channel delay and moving mass from sine runs on a rigid dummy (or
    on a reference spring of known stiffness), each with its standard error: the complex
    first-harmonic ratios H_j fitted by :math:`(k - m\omega^2) e^{-i\omega\tau}` (module
    docstring).

    Parameters
    ----------
    tests : list of Test
        The conditioned calibration runs (one sine each).
    reference_stiffness : float, optional
        The stiffness [N/m] of a reference spring fitted in place of the dummy: the runs then
        measure it in series with the rig, and the rig's stiffness is solved from the two.
    created : str, optional
        The date to record (default now, UTC).

    Returns
    -------
    Rig

    Raises
    ------
    RigError
        Fewer than two frequencies (the moving mass and the stiffness cannot be told apart),
        a run that dissipates (a damper, not a dummy), a clipped force, or a fit that finds no
        positive stiffness; each names the run.
    """
    from scipy.optimize import least_squares

    if not tests:
        raise RigError("no calibration run")
    rows = [(t, run_phasors(t)) for t in tests]
    for _, r in rows:
        r["phase"] = math.atan2(r["H"].imag, r["H"].real)
    freqs = sorted({round(r["frequency"], 3) for _, r in rows})
    if len(freqs) < 2:
        raise RigError(f"{tests[0].source}: calibration runs at one frequency only "
                       f"({freqs[0]:g} Hz): the rig's stiffness and the moving mass need sine "
                       "runs at two frequencies or more (best one low, one near the highest "
                       "test frequency)")
    w = np.array([2 * math.pi * r["frequency"] for _, r in rows])
    H = np.array([r["H"] for _, r in rows])
    # linear starts: |H| = |k - m w^2| (k - m w^2 > 0 below the rig's resonance), the phase
    # -w tau through the origin
    A = np.column_stack([np.ones_like(w), -w ** 2])
    (k0, m0), *_ = np.linalg.lstsq(A, np.abs(H), rcond=None)
    ph = np.unwrap(np.angle(H))
    tau0 = float(-np.sum(ph * w) / np.sum(w * w))
    scale = float(np.median(np.abs(H)))

    def resid(p):
        k, m, tau = p[0] * scale, p[1] * scale, p[2]
        model = (k - m * w ** 2) * np.exp(-1j * w * tau)
        e = (H - model) / scale
        return np.concatenate([e.real, e.imag])

    sol = least_squares(resid, [k0 / scale, m0 / scale, tau0], x_scale=[1.0, 1e-4, 1e-3],
                        method="lm")
    k, m, tau = sol.x[0] * scale, sol.x[1] * scale, sol.x[2]
    dof = max(2 * len(rows) - 3, 0)
    stderr = {"stiffness": None, "delay": None, "moving_mass": None}
    if dof > 0:
        J = sol.jac
        s2 = float(np.sum(sol.fun ** 2)) / dof
        try:
            cov = np.linalg.inv(J.T @ J) * s2
            stderr = {"stiffness": float(math.sqrt(max(cov[0, 0], 0.0))) * scale,
                      "moving_mass": float(math.sqrt(max(cov[1, 1], 0.0))) * scale,
                      "delay": float(math.sqrt(max(cov[2, 2], 0.0)))}
        except np.linalg.LinAlgError:
            pass
    if not k > 0:
        raise RigError(f"{tests[0].source}: the calibration finds no positive stiffness "
                       f"({k:.4g} N/m): are these runs on a dummy, and the force in N?")
    # what the fitted law leaves of each run's phase is its loss: a dummy has none
    runs = []
    for (t, r), wi in zip(rows, w):
        model = (k - m * wi ** 2) * np.exp(-1j * wi * tau)
        rest = r["H"] / model
        loss = math.degrees(math.atan2(rest.imag, rest.real))
        if abs(loss) > DUMMY_LOSS_DEG or abs(math.degrees(r["phase"])) > 45.0:
            raise RigError(f"{t.source}: {t.name}: the force leads or lags the stroke by "
                           f"{math.degrees(-r['phase']):.3g} deg ({loss:+.3g} deg beyond the "
                           "channel delay's): it dissipates, so this is not a rigid dummy (a "
                           "damper, a loose joint?); calibrate on the dummy alone")
        runs.append({"file": str(t.source), "test": t.name, "sha256": _file_hash(t.source),
                     "frequency_hz": r["frequency"],
                     "amplitude_mm": abs(r["X"]) * 1e3,
                     "storage_n_per_m": float(r["H"].real), "loss_n_per_m": float(r["H"].imag),
                     "residual": r["residual"]})
    ref = None
    k_rig = k
    if reference_stiffness is not None:
        if not reference_stiffness > 0:
            raise RigError("the reference stiffness must be positive (N/m)")
        # the runs measured the reference in series with the rig: 1/k = 1/k_ref + 1/k_rig
        if k >= reference_stiffness:
            raise RigError(f"the runs measure {k / 1e6:.4g} MN/m, stiffer than the stated "
                           f"reference spring {reference_stiffness / 1e6:.4g} MN/m: in series "
                           "with the rig it can only be softer; check the reference's stiffness")
        k_rig = 1.0 / (1.0 / k - 1.0 / reference_stiffness)
        d = (k_rig / k) ** 2  # d k_rig / d k
        if stderr["stiffness"] is not None:
            stderr["stiffness"] *= d
        ref = {"stiffness_n_per_m": float(reference_stiffness), "measured_n_per_m": float(k),
               "note": "the runs measure the reference spring in series with the rig"}
    return Rig(stiffness=float(k_rig), delay=float(tau), moving_mass=float(m), stderr=stderr,
               runs=runs, reference=ref,
               created=created or _dt.datetime.now(_dt.timezone.utc).strftime(
                   "%Y-%m-%dT%H:%M:%SZ"))


# ---------------------------------------------------------------------------------------------
# correction
# ---------------------------------------------------------------------------------------------
def correct_test(test: Test, rig: Rig) -> Test:
    """The test with the rig taken out (in place; returned): the force advanced by the
    channel delay, the moving mass's inertial force removed, the stroke less the rig's
    deflection; velocity and acceleration differentiated again from the corrected stroke, the
    nominal amplitude and velocity those of the corrected stroke.

    Parameters
    ----------
    test : Test
        A conditioned test (its ``acceleration`` channel from the measured stroke).
    rig : Rig
        The calibration.
    """
    from dampfit.bench.condition import stroke_derivatives
    from dampfit.models.simulation import delayed

    t, x, f = test.t, test.x, test.force
    done = []
    if rig.delay:
        f = delayed(t, f, -rig.delay)   # advanced: F(t + tau)
        done.append(f"force advanced by the channel delay {rig.delay * 1e3:.4g} ms")
    acc = test.channels.get("acceleration")
    if rig.moving_mass and acc is not None:
        f = f - rig.moving_mass * acc
        done.append(f"inertial force of {rig.moving_mass:.4g} kg removed")
    sel = np.ones(len(t), dtype=bool) if not test.evaluated else \
        (t >= test.evaluated[0]) & (t <= test.evaluated[1])
    if math.isfinite(rig.stiffness):
        x = x - (f - float(np.mean(f[sel]))) / rig.stiffness
        done.append(f"stroke less the rig's deflection (force / {rig.stiffness / 1e6:.4g} MN/m)")
    n = test.nominal
    if n is not None and math.isfinite(rig.stiffness):
        vel, acc, _, _ = stroke_derivatives(t, x, n.frequency)
        test.channels["velocity"], test.channels["acceleration"] = vel, acc
        a_old = 0.5 * float(np.ptp(test.x[sel]))
        a_new = 0.5 * float(np.ptp(x[sel]))
        r = a_new / a_old if a_old > 0 else 1.0
        test.nominal = Excitation(n.amplitude * r, n.frequency, n.velocity * r, n.mean)
    test.x, test.force = x, f
    src = rig.source or "the rig calibration"
    if done:
        test.conditioning.append(f"rig ({src}): " + "; ".join(done))
    test.meta["rig"] = rig.to_dict()
    return test
