r"""Frequency-domain characterisation: closed forms and the same quantities from a record.

Complex stiffness :math:`K^*(\omega) = K' + i K''` relates the first harmonics of force and
displacement, :math:`F_1 = K^* X_1`.  Equivalent stiffness and damping are
:math:`K_e = K'` [N/m] and :math:`C_e = K''/\omega` [N s/m]; the energy dissipated per cycle at
amplitude A is :math:`E = \pi A^2 K''` [J]; the loss angle is :math:`\arctan(K''/K')`.

Closed forms (linear elements):

- dashpot:    :math:`K^* = i\omega c`
- Maxwell:    :math:`K^* = \dfrac{i\omega c\,k_s}{k_s + i\omega c}`,
  :math:`C_e = \dfrac{c}{1 + (\omega\tau)^2}`, :math:`\tau = c/k_s`
- equivalent (seed 002, correct physics :math:`k(y - y_1) = k_c y_1 + c\dot y_1`):
  :math:`K^* = \dfrac{k (k_c + i\omega c)}{k + k_c + i\omega c}`,
  :math:`K_e = k\dfrac{k_c(k + k_c) + \omega^2 c^2}{(k + k_c)^2 + \omega^2c^2}`,
  :math:`C_e = \dfrac{k^2 c}{(k + k_c)^2 + \omega^2 c^2}`.

The seed paper writes :math:`k(y - y_1) + k_c y_1 + c\dot y_1 = 0` instead.  Its periodic
solution has :math:`K^* = -k(k_c + i\omega c)/(k - k_c - i\omega c)`, whose imaginary part is
:math:`-k^2\omega c/[(k-k_c)^2 + \omega^2 c^2] < 0` for every positive k, k_c, c: a damper that
generates energy (:math:`\oint F\,dx < 0`).  Its homogeneous solution grows as
:math:`e^{(k - k_c)t/c}`, so for k > k_c it cannot even be integrated forward in time.  The
paper's printed C_e (its eq. 10) is negative whenever k < 2 k_c.  dampfit implements the
correct form; :func:`equivalent_paper_form` exists only to document and test the discrepancy.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dampfit.models import kernel as K
from dampfit.models.compose import get_model
from dampfit.models.signals import loop_work


def dashpot_kstar(omega, c):
    """Complex dynamic stiffness of a linear dashpot, K*(omega) = i omega c.

    Parameters
    ----------
    omega : float or array_like
        Angular frequency [rad/s].
    c : float
        Damping coefficient [N s/m].

    Returns
    -------
    complex ndarray
        K* [N/m]: K' = 0, K'' = omega c.
    """
    return 1j * np.asarray(omega, dtype=float) * c


def maxwell_kstar(omega, k_s, c):
    """Complex dynamic stiffness of a linear Maxwell element (spring k_s in series with dashpot c).

    K*(omega) = i omega c k_s / (k_s + i omega c).

    Parameters
    ----------
    omega : float or array_like
        Angular frequency [rad/s].
    k_s : float
        Series stiffness [N/m].
    c : float
        Damping coefficient [N s/m].

    Returns
    -------
    complex ndarray
        K* [N/m].
    """
    w = np.asarray(omega, dtype=float)
    return 1j * w * c * k_s / (k_s + 1j * w * c)


def equivalent_kstar(omega, k, k_c, c):
    """Complex dynamic stiffness of the equivalent-parameter model (k in series with k_c || c).

    K*(omega) = k (k_c + i omega c) / (k + k_c + i omega c), the correct-sign form of seed 002.

    Parameters
    ----------
    omega : float or array_like
        Angular frequency [rad/s].
    k : float
        Joint (series) stiffness [N/m].
    k_c : float
        Oil stiffness in parallel with the dashpot [N/m].
    c : float
        Damping coefficient [N s/m].

    Returns
    -------
    complex ndarray
        K* [N/m].
    """
    w = np.asarray(omega, dtype=float)
    return k * (k_c + 1j * w * c) / (k + k_c + 1j * w * c)


def equivalent_ke_ce(omega, k, k_c, c):
    """Closed-form K_e [N/m] and C_e [N s/m] of the (correct) equivalent-parameter model."""
    w = np.asarray(omega, dtype=float)
    den = (k + k_c) ** 2 + (w * c) ** 2
    return k * (k_c * (k + k_c) + (w * c) ** 2) / den, k * k * c / den


def equivalent_paper_form(omega, k, k_c, c):
    """The seed paper's sign form: periodic-solution K* and its printed (eq. 9, 10) K_e, C_e.
    Returned only to demonstrate that it is not dissipative; never used for simulation."""
    w = np.asarray(omega, dtype=float)
    kstar = -k * (k_c + 1j * w * c) / (k - k_c - 1j * w * c)
    den = (k - k_c) ** 2 + (c * w) ** 2
    ke_printed = k * ((c * w) ** 2 + k_c * (k - k_c)) / den
    ce_printed = c * (k * (k - k_c) - k * k_c) / den
    return kstar, ke_printed, ce_printed


def energy_per_cycle_closed(kstar, amplitude):
    """E = pi A^2 K'' [J] for a sine of amplitude A [m]."""
    return np.pi * amplitude ** 2 * np.imag(kstar)


@dataclass
class Harmonic:
    """First-harmonic description of a steady periodic record."""

    frequency: float       # Hz
    amplitude: float       # displacement amplitude A [m]
    force_amplitude: float  # |F1| [N]
    k_storage: float       # K' [N/m]
    k_loss: float          # K'' [N/m]
    energy_per_cycle: float  # mean loop work over the whole cycles, J (> 0 for a damper)
    c_eq: float            # E / (pi omega A^2) [N s/m]
    loss_angle: float      # rad
    cycles: int

    @property
    def kstar(self) -> complex:
        """The first-harmonic complex stiffness K' + i K'' [N/m].

        Returns
        -------
        complex
        """
        return complex(self.k_storage, self.k_loss)

    @property
    def k_e(self) -> float:
        """Equivalent stiffness K_e = K' [N/m].

        Returns
        -------
        float
        """
        return self.k_storage

    @property
    def c_e(self) -> float:
        """Equivalent damping C_e = K'' / omega [N s/m].

        Returns
        -------
        float
        """
        return self.k_loss / (2 * np.pi * self.frequency)


LONG_RECORD = 200_000   # samples beyond which first_harmonic solves its normal equations


def first_harmonic(t, x, force, frequency: float) -> Harmonic:
    """K', K'', energy per cycle, c_eq and loss angle from a record at a known frequency [Hz].

    Uses the largest whole number of cycles at the end of the record (steady state).  The
    harmonics are least-squares projections on [1, sin, cos]; the energy is the trapezoidal
    loop integral of F dx over those cycles, divided by their number.
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    f = np.asarray(force, dtype=float)
    period = 1.0 / frequency
    ncyc = int(np.floor((t[-1] - t[0]) / period + 1e-9))
    if ncyc < 1:
        raise ValueError("record shorter than one period")
    sel = t >= t[-1] - ncyc * period - 1e-12
    ts, xs, fs = t[sel], x[sel], f[sel]
    w = 2 * np.pi * frequency
    sn = np.sin(w * ts)
    cs = np.cos(w * ts)
    if len(ts) > LONG_RECORD:
        # a long record: least squares on [1, sin, cos] by its 3 x 3 normal equations (well
        # conditioned over whole cycles, where the three are nearly orthogonal), no n x 3
        # matrix and no SVD of it (2 M samples: 0.3 s by lstsq); the same solution to about
        # 1e-12, but a fit's path can turn on less (the starting values of the fits come
        # from here: shorter records keep lstsq, whose answers the fits were tuned on)
        s1, c1 = sn.sum(), cs.sum()
        sc = sn @ cs
        A = np.array([[len(ts), s1, c1], [s1, sn @ sn, sc], [c1, sc, cs @ cs]])
        cx = np.linalg.solve(A, np.array([xs.sum(), sn @ xs, cs @ xs]))
        cf = np.linalg.solve(A, np.array([fs.sum(), sn @ fs, cs @ fs]))
    else:
        basis = np.column_stack([np.ones_like(ts), sn, cs])
        cx, *_ = np.linalg.lstsq(basis, xs, rcond=None)
        cf, *_ = np.linalg.lstsq(basis, fs, rcond=None)
    # phasors: a sin(wt) + b cos(wt) = Re((b - i a) e^{iwt})
    X1 = complex(cx[2], -cx[1])
    F1 = complex(cf[2], -cf[1])
    kstar = F1 / X1
    A = abs(X1)
    E = loop_work(xs, fs) / ncyc
    return Harmonic(frequency=frequency, amplitude=A, force_amplitude=abs(F1),
                    k_storage=kstar.real, k_loss=kstar.imag, energy_per_cycle=E,
                    c_eq=E / (np.pi * w * A * A), loss_angle=float(np.arctan2(kstar.imag, kstar.real)),
                    cycles=ncyc)


def mass_maxwell_kstar(omega, k_s, c, m):
    """2-DOF linear Maxwell with internal mass m between spring and dashpot:
    K* = k_s (i w c - w^2 m) / (k_s + i w c - w^2 m)."""
    w = np.asarray(omega, dtype=float)
    z = 1j * w * c - w * w * m
    return k_s * z / (k_s + z)


def closed_form_kstar(model, params, omega):
    """Closed-form K*(omega) of a composed model made only of linear elements, or None.

    Covered: linear dashpot; series stiffness + linear dashpot (Maxwell); with a parallel
    stiffness (equivalent-parameter model); with an internal mass.

    Examples
    --------
    A Maxwell element at its corner frequency k_s / c: storage and loss stiffness k_s / 2:

    >>> from dampfit.models.frequency import closed_form_kstar
    >>> k = closed_form_kstar("maxwell+linear", {"k_s": 20e6, "c": 2e5}, [100.0])[0]
    >>> round(float(k.real) / 1e6, 6), round(float(k.imag) / 1e6, 6)
    (10.0, 10.0)
    """
    model = get_model(model)
    vals = model.params.resolve(params)
    names = set(model.element_names()) - {"offset"}
    spec = model.compile(vals)
    if "linear" not in names or not names <= {"linear", "series_stiffness", "parallel_stiffness",
                                               "internal_mass"}:
        return None
    c = float(spec.law_params[2 + 2 * int(spec.law_params[0])])  # slope of the linear law
    k = spec.p[K.P_KT]
    kc = spec.p[K.P_KPAR]
    m = spec.p[K.P_MASS]
    w = np.asarray(omega, dtype=float)
    if "series_stiffness" not in names:
        return kc + dashpot_kstar(w, c)
    z = 1j * w * c - w * w * m + kc
    return k * z / (k + z)


def simulated_kstar(model, params, frequencies, amplitude, cycles=6, points_per_cycle=400):
    """First-harmonic K', K'' [N/m], c_eq [N s/m] and loss angle of any model, from simulated
    steady-state sines of amplitude [m] at each frequency [Hz] (the last whole cycles)."""
    from dampfit.models.simulation import simulate

    out = []
    for f in np.atleast_1d(frequencies):
        t = np.arange(int(cycles * points_per_cycle) + 1) / (points_per_cycle * f)
        x = amplitude * np.sin(2 * np.pi * f * t)
        force = simulate(model, params, t, x)
        keep = t >= t[-1] - 2.0 / f - 1e-12
        out.append(first_harmonic(t[keep], x[keep], force[keep], f))
    return out


@dataclass
class KstarTable:
    """A model's first harmonic at one amplitude over frequencies (``dampfit kstar``).

    Attributes
    ----------
    model : str
        The model's name.
    card : str or None
        The card it came from (None: a model and parameters).
    amplitude_m : float
        The stroke amplitude [m].
    params : dict
        The model's parameter values (SI).
    rows : list of dict
        Per frequency: ``frequency_hz``, ``k_storage_n_per_m``, ``k_loss_n_per_m`` [N/m],
        ``c_eq_ns_per_m``, ``c_e_ns_per_m`` [N s/m], ``loss_angle_deg``,
        ``energy_per_cycle_j`` [J]; ``closed_form`` (its K', K'') for a model of linear
        elements.
    """

    model: str
    card: str | None
    amplitude_m: float
    params: dict
    rows: list

    def to_dict(self) -> dict:
        """The JSON document.

        Returns
        -------
        dict
        """
        return dict(self.__dict__)

    def report(self, what: str | None = None) -> str:
        """The table ``dampfit kstar`` prints.

        Parameters
        ----------
        what : str, optional
            How the model is named in the title (default its name).

        Returns
        -------
        str
        """
        closed = any("closed_form" in r for r in self.rows)
        out = [f"{what or self.model}: first harmonic at amplitude {self.amplitude_m * 1e3:g} mm",
               f"{'f [Hz]':>8} {'K_e [MN/m]':>11} {'C_e [kN s/m]':>13} {'loss [deg]':>10} "
               f"{'E/cycle [J]':>11}" + ("  closed form K_e, C_e" if closed else "")]
        for r in self.rows:
            f = r["frequency_hz"]
            extra = ""
            if "closed_form" in r:
                ks = r["closed_form"]
                extra = (f"  {ks['k_storage_n_per_m'] / 1e6:9.4f} "
                         f"{ks['k_loss_n_per_m'] / (2 * np.pi * f) / 1e3:10.3f}")
            out.append(f"{f:8.3g} {r['k_storage_n_per_m'] / 1e6:11.4f} "
                       f"{r['c_e_ns_per_m'] / 1e3:13.3f} {r['loss_angle_deg']:10.2f} "
                       f"{r['energy_per_cycle_j']:11.3f}{extra}")
        return "\n".join(out)


def kstar_table(model, params: dict, frequencies, amplitude: float,
                card: str | None = None) -> KstarTable:
    """The first harmonic of ``model`` at ``amplitude`` [m] over ``frequencies`` [Hz], from
    simulated steady sines (:func:`simulated_kstar`), beside the closed form where the model
    has one (:func:`closed_form_kstar`).

    Parameters
    ----------
    model : DamperModel or str
        The model.
    params : dict
        Its parameter values (SI).
    frequencies : sequence of float
        Frequencies [Hz].
    amplitude : float
        Stroke amplitude [m].
    card : str, optional
        The card the model came from (said in the result).

    Returns
    -------
    KstarTable
    """
    m = get_model(model)
    fr = [float(f) for f in np.atleast_1d(frequencies)]
    sims = simulated_kstar(m, params, fr, amplitude)
    closed = closed_form_kstar(m, params, 2 * np.pi * np.asarray(fr))
    rows = []
    for i, (f, h) in enumerate(zip(fr, sims)):
        row = {"frequency_hz": f, "k_storage_n_per_m": h.k_storage, "k_loss_n_per_m": h.k_loss,
               "c_eq_ns_per_m": h.c_eq, "c_e_ns_per_m": h.c_e,
               "loss_angle_deg": np.degrees(h.loss_angle),
               "energy_per_cycle_j": h.energy_per_cycle}
        if closed is not None:
            ks = closed[i]
            row["closed_form"] = {"k_storage_n_per_m": ks.real, "k_loss_n_per_m": ks.imag}
        rows.append(row)
    return KstarTable(model=m.name, card=card, amplitude_m=amplitude, params=params, rows=rows)

