"""Three effects hidden at once, their sizes drawn at random when the test runs, in campaigns
from the independent bench (``tests/fitting/independent.py``).

Each triple must be found - the three effects named, nothing else - with each size within the
tolerance a single hidden effect has (10 %; 15 % for a by-pass force ratio), and the final
held-out NRMSE within HOLDOUT_MAX.  The draw's seed is printed in every failure; set
``DAMPFIT_TEST_SEED`` to run the same draw again.
"""
from __future__ import annotations

import os
import secrets

import numpy as np
import pytest

from dampfit.bench.ingest import ingest
from dampfit.fitting.diagnosis import diagnose, diagnosis_document

from tests.fitting import independent as ind

TOL = {"force_ratio": 0.15}
# the final held-out NRMSE a triple must reach.  Known to fail: seed 870744007 (an FSD
# by-pass, t_open 0.51 s, a 0.27 mm play, a 4.7 ms delay) finds all three within 5 % of their
# sizes but leaves 2.07 % held out, 4.2 % of it on the 0.08 Hz stroke (the same on the code
# before the search's split); not yet understood, so the bound stays (docs/diagnosis.md,
# "Tests of the diagnosis")
HOLDOUT_MAX = 0.02
# the catalogue's sizes a test bench would meet (and a diagnosis must find), by parameter
RANGES = {"delay": (3e-3, 8e-3), "f_c": (250.0, 450.0), "play": (0.15e-3, 0.3e-3),
          "x_h": (0.034, 0.038), "force_ratio": (0.35, 0.5), "k_gas": (15e3, 25e3),
          "t_open": (0.45, 0.6), "kappa": (0.007, 0.012), "mass": (30.0, 40.0),
          "k_t": (4e6, 6e6), "k_c": (10e6, 14e6)}
# the parameters each effect reports (the truth's keys)
PARAMS = {"channel_delay": ("delay",), "friction": ("f_c",), "backlash": ("play",),
          "position_bypass": ("x_h", "force_ratio"), "gas_spring": ("k_gas",),
          "fsd_bypass": ("t_open", "force_ratio"), "thermal_fade": ("kappa",),
          "inertia": ("mass",), "stiffness_asymmetry": ("k_t", "k_c")}
# every effect three times or more, the pairs the notes found hard among them
TRIPLES = [("gas_spring", "friction", "backlash"), ("fsd_bypass", "thermal_fade", "friction"),
           ("position_bypass", "thermal_fade", "gas_spring"),
           ("inertia", "position_bypass", "friction"), ("channel_delay", "friction", "gas_spring"),
           ("fsd_bypass", "backlash", "channel_delay"),
           ("stiffness_asymmetry", "gas_spring", "friction"),
           ("inertia", "channel_delay", "friction"), ("thermal_fade", "friction", "backlash"),
           ("fsd_bypass", "gas_spring", "inertia"),
           ("position_bypass", "channel_delay", "backlash"),
           ("thermal_fade", "channel_delay", "gas_spring")]
SEED = int(os.environ.get("DAMPFIT_TEST_SEED") or secrets.randbelow(2 ** 31))


def draw(effects, rng: np.random.Generator) -> dict:
    """Sizes for ``effects`` drawn uniformly within :data:`RANGES`.

    Parameters
    ----------
    effects : tuple of str
    rng : numpy.random.Generator
    """
    return {p: float(rng.uniform(*RANGES[p])) for e in effects for p in PARAMS[e]}


def check(d: dict, effects, truth: dict) -> list[str]:
    """What a diagnosis document got wrong about ``truth`` (empty when nothing).

    Parameters
    ----------
    d : dict
        The diagnosis document.
    effects : tuple of str
        The hidden effects.
    truth : dict
        Their sizes.
    """
    found = {f["effect"]: f for f in d["findings"]}
    wrong = []
    if set(found) != set(effects):
        wrong.append(f"found {sorted(found)}")
    for e in set(found) & set(effects):
        for p in PARAMS[e]:
            got = found[e]["params"][p]["value"]
            if abs(got / truth[p] - 1.0) > TOL.get(p, 0.10):
                wrong.append(f"{p} {got:.4g} for {truth[p]:.4g}")
    if d["final_metrics"]["holdout_nrmse"] >= HOLDOUT_MAX:
        wrong.append(f"held-out {100 * d['final_metrics']['holdout_nrmse']:.2f} %")
    return wrong


@pytest.mark.slow
@pytest.mark.parametrize("effects", TRIPLES, ids=["+".join(t) for t in TRIPLES])
def test_three_hidden_effects_of_random_size_are_found(tmp_path, effects):
    i = TRIPLES.index(effects)
    rng = np.random.default_rng([SEED, i])
    truth = draw(effects, rng)
    folder = ind.write_campaign(tmp_path / "c", truth, seed=int(rng.integers(2 ** 31)))
    d = diagnosis_document(diagnose(ingest([folder]), progress=False))
    wrong = check(d, effects, truth)
    assert not wrong, f"DAMPFIT_TEST_SEED={SEED}: {truth}: " + "; ".join(wrong)
