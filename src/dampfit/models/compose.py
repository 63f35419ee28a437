r"""Composed damper models and the registry of named models.

A :class:`DamperModel` is an ordered list of :mod:`dampfit.models.elements` with their public parameter
names.  Named models (``maxwell``, ``ifsd``...) are recipes; any model can be extended by element
names, as in ``get_model("maxwell+friction+gas_spring")``.

Named models
------------
``dashpot``       rigid asymmetric bilinear dashpot:  F = f_d(x')
``maxwell``       series stiffness + asymmetric bilinear dashpot:  F = k_s (x - x_d) = f_d(x_d')
``maxwell_mass``  2-DOF (seed 000): m x_d'' = k_s (x - x_d) - f_d(x_d'),  F = k_s (x - x_d)
``equivalent``    three-element model of seed 002, with the correct physics:
                  k (y - y1) = k_c y1 + c y1',  F = k (y - y1)
                  (the paper writes k (y - y1) + k_c y1 + c y1' = 0, which generates energy;
                  see models.frequency.equivalent_paper_form)
``ifsd``          maxwell + frequency-selective by-pass (seed 000)
``pdyd``          maxwell + position-dependent by-pass beyond |x| > x_h (seed 001)
``bingham``       MR / friction device: F = f_c sign(x') + c0 x' (+ f0, the offset)
``bouc_wen``      MR device with pre-yield hysteresis: F = alpha k x + (1 - alpha) k z + c0 x'
``lugre``         friction device (LuGre): F = sigma0 z + sigma2 x', Stribeck breakaway
``lugre_play``    the same driven through a free play of half-width play_lg
``lugre_play_asymmetric``  the same with its friction levels per direction
``active_yaw``    maxwell + a commanded force actuator (seed 004's ADD, models.actuator):
                  F = k_s (x - x_d) + F_a,  tau F_a' = sigma(x) clip(F_cmd, +-F_max) - F_a
"""
from __future__ import annotations

from dataclasses import dataclass
from collections.abc import Mapping

from dampfit.models import elements as E
from dampfit.models.kernel import P_RIGID
from dampfit.models.params import ModelError, ParamSet


@dataclass(frozen=True)
class Recipe:
    """A named model's recipe: the elements it is built from.

    Parameters
    ----------
    name : str
        Model name (``"maxwell"``).
    parts : tuple of (str, dict, dict)
        Per element: its registry name, parameter renames (canonical -> public name) and
        default values (SI) overriding the element's.
    doc : str
        One-line description shown by ``dampfit models``.
    """
    name: str
    parts: tuple[tuple[str, dict, dict, tuple], ...]  # (element, renames, defaults, free)
    doc: str


_MODELS: dict[str, Recipe] = {}


def register_model(name: str, parts, doc: str) -> None:
    """Register a named model built from elements.

    Parameters
    ----------
    name : str
        The model's name; must be new and contain no ``+``.
    parts : iterable
        Element registry names, or ``(name, renames, defaults)`` tuples (renames map the
        element's canonical parameter names to public ones, defaults are SI values), or
        ``(name, renames, defaults, free)`` with the canonical names a fitter may move that
        the element holds by default.
    doc : str
        One-line description.

    Raises
    ------
    ModelError
        If the name is taken or contains ``+``.
    """
    if name in _MODELS or "+" in name:
        raise ModelError(f"model name {name!r} registered twice or contains '+'")
    norm = []
    for part in parts:
        if isinstance(part, str):
            part = (part, {}, {})
        norm.append((part[0], dict(part[1]), dict(part[2]),
                     tuple(part[3]) if len(part) > 3 else ()))
    _MODELS[name] = Recipe(name, tuple(norm), doc)


register_model("dashpot", ["bilinear"], "rigid asymmetric bilinear dashpot (no series spring)")
register_model("maxwell", ["series_stiffness", "bilinear"],
               "series stiffness + asymmetric bilinear dashpot")
register_model("maxwell_mass", ["series_stiffness", "internal_mass", "bilinear"],
               "2-DOF Maxwell: internal mass between series spring and dashpot (seed 000)")
register_model(
    "equivalent",
    [("series_stiffness", {"k_s": "k"}, {"k_s": 25e6}),
     ("linear", {}, {"c": 110e3}),
     ("parallel_stiffness", {}, {"k_c": 4e6})],
    "equivalent-parameter model (seed 002): joint stiffness k in series with (k_c || c)",
)
register_model("ifsd", ["series_stiffness", "bilinear", "fsd_bypass"],
               "Maxwell + frequency-selective (FSD) by-pass (seed 000)")
register_model("pdyd", ["series_stiffness", "bilinear", "position_bypass"],
               "Maxwell + position-dependent by-pass beyond |x| > x_h (seed 001)")
register_model("bingham", [("linear", {"c": "c0"}, {"c": 2e3}), ("friction", {}, {"f_c": 100.0})],
               "Bingham model of an MR or friction device: F = f_c sign(x') + c0 x' (+ the "
               "offset f0, fitted per test as the load-cell offset)")
register_model("herschel_bulkley",
               [("power_law", {"c_rebound": "c_hb_rebound", "n_rebound": "m_hb_rebound",
                               "c_compression": "c_hb_compression",
                               "n_compression": "m_hb_compression"},
                 {"c_rebound": 2e3, "n_rebound": 0.7, "c_compression": 2e3,
                  "n_compression": 0.7}),
                ("friction", {}, {"f_c": 100.0})],
               "Herschel-Bulkley model of an MR device (Bingham with a concave post-yield "
               "branch): F = f_c sign(x') + c_hb |x'|^m_hb sign(x') per direction (+ the "
               "offset f0, fitted per test as the load-cell offset)")
register_model("bouc_wen", [("linear", {"c": "c0"}, {"c": 2e3}), "bouc_wen"],
               "Bouc-Wen model (standard form): F = alpha k x + (1 - alpha) k z + c0 x', "
               "z' = A x' - beta |x'| |z|^(n-1) z - gamma x' |z|^n")
register_model("spencer", ["spencer", ("parallel_stiffness", {"k_c": "k1"}, {"k_c": 500.0})],
               "Spencer's modified Bouc-Wen MR damper: F = c1 y' + k1 x, (c0 + c1) y' = "
               "alpha z + c0 x' + k0 (x - y), z' = -gamma |w'| z |z|^(n-1) - beta w' |z|^n "
               "+ A w', w = x - y")
register_model("spencer_input",
               [("spencer", {}, {}, ("alpha_b_sp", "c0_b_sp", "c1_b_sp")),
                ("parallel_stiffness", {"k_c": "k1"}, {"k_c": 500.0})],
               "Spencer's MR damper in the paper's form: alpha, c0 and c1 affine in the control "
               "input (alpha = alpha_sp + alpha_b_sp u ...), fitted over every operating point "
               "at once, each test at its own input")
register_model("lugre", [("linear", {"c": "sigma2"}, {"c": 100.0}), "lugre"],
               "LuGre friction device: F = sigma0 z + sigma2 x', z' = x' - sigma0 |x'| z / g(x'),"
               " g = F_c + (F_s - F_c) exp(-(x' / v_s)^2)")
register_model("lugre_play", [("linear", {"c": "sigma2"}, {"c": 100.0}),
                              ("lugre", {}, {"play_lg": 0.2e-3}, ("play_lg",))],
               "LuGre friction device driven through a free play of half-width play_lg (zero "
               "force while the rod crosses the gap)")
register_model("lugre_play_asymmetric",
               [("linear", {"c": "sigma2"}, {"c": 100.0}),
                ("lugre", {}, {"play_lg": 0.2e-3}, ("play_lg",)), "lugre_asymmetry"],
               "LuGre friction device through a free play with its levels per direction "
               "(fc_lg, fs_lg forwards; fc_lg_compression, fs_lg_compression backwards)")
register_model("active_yaw", ["series_stiffness", "bilinear", "actuator"],
               "active yaw damper (seed 004's ADD): Maxwell damper + a commanded force "
               "F_a, tau_act F_a' = clip(F_cmd, +-f_max) - F_a, 0 beyond +-stroke_limit")


def model_names() -> list[str]:
    """Names of the registered models, in registration order.

    Returns
    -------
    list of str
    """
    return list(_MODELS)


def model_doc(name: str) -> str:
    """The one-line description of a registered model.

    Parameters
    ----------
    name : str
        A registered model name.

    Returns
    -------
    str
    """
    return _MODELS[name].doc


class DamperModel:
    """A composed damper model: elements, their public parameters, and the kernel spec."""

    def __init__(self, elements: list[E.Element], name: str) -> None:
        self.name = name
        self.elements = list(elements)
        roles = [e.role for e in self.elements]
        if roles.count("law") != 1:
            raise ModelError(f"model {name!r} needs exactly one dashpot law, has {roles.count('law')}")
        for single in ("series", "play", "mass"):
            if roles.count(single) > 1:
                raise ModelError(f"model {name!r} has more than one {single} element")
        names = [e.name for e in self.elements]
        if len(set(names)) != len(names):
            raise ModelError(f"model {name!r} repeats an element: {names}")
        self.damper_params = ParamSet()
        self.measurement_params = ParamSet()
        self._public: list[dict[str, str]] = []
        taken: set[str] = set()
        for e in self.elements:
            mapping = {}
            target = self.measurement_params if e.role == "measurement" else self.damper_params
            for p in e.public_params():
                canon = next(c for c, pub in e.names.items() if pub == p.name)
                pub = p.name if p.name not in taken else f"{e.name}_{p.name}"
                if pub in taken:
                    raise ModelError(f"parameter name clash on {pub!r} in model {name!r}")
                taken.add(pub)
                target.add(p.renamed(pub))
                mapping[canon] = pub
            self._public.append(mapping)
        self.compile()  # validates the composition with the defaults

    # -- parameters --------------------------------------------------------------------------
    @property
    def params(self) -> ParamSet:
        """All parameters: damper first, then measurement-chain terms."""
        return ParamSet.of(list(self.damper_params) + list(self.measurement_params))

    def defaults(self) -> dict[str, float]:
        """Default values of all parameters.

        Returns
        -------
        dict of str to float
            Parameter name -> default value (SI), damper first, then measurement terms.
        """
        return self.params.values()

    def element_names(self) -> list[str]:
        """Registry names of the model's elements, in composition order.

        Returns
        -------
        list of str
        """
        return [e.name for e in self.elements]

    def role_params(self, role: str) -> list[str]:
        """The public names of the parameters of the elements in ``role`` (e.g. "law")."""
        return [pub for e, names in zip(self.elements, self._public) if e.role == role
                for pub in names.values()]

    def has(self, element: str) -> bool:
        """Whether the model contains an element.

        Parameters
        ----------
        element : str
            Element registry name (``"friction"``).

        Returns
        -------
        bool
        """
        return element in self.element_names()

    @property
    def rigid(self) -> bool:
        """True when the model has no series stiffness (the piston follows the input exactly).

        Returns
        -------
        bool
        """
        return not any(e.role == "series" for e in self.elements)

    # -- composition -------------------------------------------------------------------------
    def extend(self, *names: str, **kwargs) -> DamperModel:
        """A new model with further elements (by registry name or as Element instances)."""
        elems = list(self.elements)
        label = self.name
        for n in names:
            el = n if isinstance(n, E.Element) else E.element_class(n)(**kwargs.get(n, {}))
            if any(x.name == el.name for x in elems):
                raise ModelError(f"model {label!r} already has element {el.name!r}")
            drop = set(el.replaces)
            if el.role in ("law", "series"):
                drop |= {x.name for x in elems if x.role == el.role}
            elems = [x for x in elems if x.name not in drop]
            # keep the series path first, the law before parallel terms
            elems.append(el)
            label = f"{label}+{el.name}"
        order = {"series": 0, "play": 1, "mass": 2, "law": 3, "parallel": 4, "valve": 5,
                 "thermal": 6, "actuator": 7, "measurement": 8}
        elems.sort(key=lambda x: order[x.role])
        return DamperModel(elems, label)

    # -- kernel ------------------------------------------------------------------------------
    def compile(self, values: Mapping[str, float] | None = None) -> E.KernelSpec:
        """Compile the model for the kernel with the given parameter values.

        Parameters
        ----------
        values : mapping of str to float, optional
            Parameter values by public name (SI); missing ones take their defaults.  Values are
            checked against the parameters' bounds.

        Returns
        -------
        KernelSpec
            The kernel's parameter vector, law table and measurement terms.

        Raises
        ------
        ModelError
            On an unknown name, a value out of bounds, or a model without a dashpot law.
        """
        vals = self.params.resolve(values)
        spec = E.KernelSpec()
        for e, mapping in zip(self.elements, self._public):
            e.apply(spec, lambda canon, m=mapping: vals[m[canon]])
        if spec.law_type < 0:
            raise ModelError(f"model {self.name!r} has no dashpot law")
        spec.p[P_RIGID] = 1.0 if spec.rigid else 0.0
        return spec

    def describe(self) -> str:
        """A text table of the model: its elements, and every parameter with default, unit, bounds.

        Returns
        -------
        str
            What ``dampfit models NAME`` prints.
        """
        lines = [f"model {self.name}: " + ", ".join(e.doc for e in self.elements)]
        for p in self.params:
            fixed = "" if p.vary else " (fixed)"
            lines.append(f"  {p.name:<22} {p.value:>12.6g} {p.unit:<10} [{p.min:g}, {p.max:g}]"
                         f"{fixed}  {p.doc}")
        return "\n".join(lines)

    def __repr__(self) -> str:
        return f"DamperModel({self.name!r}, params={self.params.names()})"


def get_model(spec: str | DamperModel) -> DamperModel:
    """Model by name, optionally extended with element names: ``"maxwell+friction"``.

    Parameters
    ----------
    spec : str or DamperModel
        The name (a registered model, ``+`` further elements) or a model, returned as it is.

    Returns
    -------
    DamperModel

    Examples
    --------
    >>> from dampfit import models
    >>> m = models.get_model("maxwell+friction")
    >>> m.params.names()[:2], m.rigid
    (['k_s', 'c1_rebound'], False)
    """
    if isinstance(spec, DamperModel):
        return spec
    tokens = [t.strip() for t in str(spec).split("+") if t.strip()]
    if not tokens:
        raise ModelError("empty model name")
    base = tokens[0]
    if base not in _MODELS:
        raise ModelError(
            f"unknown model {base!r}; known models: {', '.join(_MODELS)}; elements that can be "
            f"added with '+': {', '.join(E.element_names())}"
        )
    r = _MODELS[base]
    elems = [E.element_class(n)(names=ren, free=free, **dfl) for n, ren, dfl, free in r.parts]
    model = DamperModel(elems, base)
    if len(tokens) > 1:
        model = model.extend(*tokens[1:])
    return model


def bilinear_values(c1: float, v_knee: float, c2: float) -> dict[str, float]:
    """Symmetric bilinear parameter set (same law in rebound and compression)."""
    return {"c1_rebound": c1, "v_knee_rebound": v_knee, "c2_rebound": c2,
            "c1_compression": c1, "v_knee_compression": v_knee, "c2_compression": c2}


