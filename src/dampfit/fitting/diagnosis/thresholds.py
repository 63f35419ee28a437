"""The effect search's thresholds in one table (:data:`THRESHOLDS`), each with what it decides
and the reason for its value; the rules that use them are :mod:`.rules`.  The table is printed
in docs/diagnosis.md, "The search's thresholds", by ``python -m
dampfit.fitting.diagnosis.thresholds`` (a test checks the two agree).
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Threshold:
    """One threshold of the search.

    Attributes
    ----------
    name : str
        Its module constant.
    value : float
        Its value.
    unit : str
        Its unit (``-`` for a share or a ratio of NRMSEs).
    rule : str
        What it decides.
    why : str
        The reason for the value.
    """

    name: str
    value: float
    unit: str
    rule: str
    why: str


_GAIN = 0.10
THRESHOLDS: tuple[Threshold, ...] = (
    Threshold("MIN_HOLDOUT_GAIN", _GAIN, "-",
              "an effect is accepted when it lowers the held-out NRMSE by this share",
              "a tenth of the error: on the benches' hidden-effect campaigns (tests/fitting/"
              "test_diagnose_pairs.py, test_diagnose_triples.py) no absent effect reaches it "
              "and every hidden one does; chosen, not fitted to a case"),
    Threshold("ACCURACY", 0.005, "-", "no effect is added once the held-out NRMSE is below "
              "it (the bench's force accuracy; a command-line option)",
              "half a per cent of the force range: a load cell's class 0.5; below it a gain "
              "fits the load cell's noise (a gas stiffness and a delay that cancel at one "
              "frequency once won 14 % of a 0.46 % error)"),
    Threshold("IN_SAMPLE_GAIN", 0.5 * _GAIN, "-",
              "an effect not named by the residual is judged held out only when it gains "
              "this in-sample",
              "an effect cannot gain on held-out tests what it does not gain on the fitted "
              "ones; half the held-out gain leaves room for a fit that predicts better than "
              "it fits"),
    Threshold("SCREEN_GAIN", 0.5 * _GAIN, "-",
              "a screened effect (its own parameters fitted, the model held) goes on to a "
              "full refit when it gains this in-sample",
              "as IN_SAMPLE_GAIN: the screen is the cheap half of the same question"),
    Threshold("IN_SAMPLE_KEEP", 0.98, "-",
              "an accepted effect must also bring the in-sample NRMSE to at most this share",
              "a model that predicts better but fits no better has gained from its starts, "
              "not from its physics"),
    Threshold("MIN_SCORE", 0.05, "-",
              "an effect is refitted when its score test says it can explain this share of "
              "the residual (scoring.MIN_SCORE)",
              "the score test is a linearisation about the current fit and under-states a "
              "nonlinear effect (a play, a valve): the bar is half the acceptance gain"),
    Threshold("LEADER_RATIO", 3.0, "-",
              "a leader scoring this many times the runner-up is refitted alone",
              "saves refits: a runner-up skipped is refitted at the next step, or in the "
              "exhaustive step when the leader fails"),
    Threshold("JUDGED", 2, "fits",
              "held-out fits for this many of the best in-sample candidates (and every named "
              "cause)", "a cost cap (each judgement is a fit per fold); the exhaustive step judges "
              "every refit"),
    Threshold("REFIT_STARTS", 3, "starts",
              "a full refit fits this many of an effect's starts, ranked by first cost",
              "a cost cap: the starts are ranked by their first cost (holdout.rank_starts), so "
              "the ones cut are the worst-placed"),
    Threshold("STRUCTURED_RHO", 0.2, "-",
              "a residual whose lag-1 autocorrelation is above this is structured: a step "
              "whose leaders fail then refits every remaining effect",
              "white noise gives about 0; the independent benches' noise and quantisation "
              "-0.5 to -0.2 once every hidden effect is in the model; a missing friction, gas "
              "spring or inertia 0.3 to 0.94"),
    Threshold("REPLACE_TOLERANCE", _GAIN, "-",
              "a physical element in place of an unphysical law shape (a friction for a step "
              "at v = 0) is accepted while it predicts within this share of the shape",
              "a replacement adds no freedom, it removes some (the step's knee and slopes): "
              "it needs to match, not beat; a knee that fits a rig's ringing a little better "
              "is no evidence of a valve"),
    Threshold("REPLACE_GAIN", _GAIN, "-",
              "... and must gain this over the law with the step held out of it",
              "as every finding, a replacement needs a measured gain: a 14.6 kN friction that "
              "left the held-out error where it was (43.2 -> 43.3 %) was once accepted as the "
              "replacement of a law the base fit had bent around a channel delay"),
    Threshold("COMPANION_GAIN", 0.5 * _GAIN, "-",
              "the free play tried beside an accepted replacement friction is kept when it "
              "gains this held out",
              "one hypothesis named in advance (a friction device's linkage), not the best of "
              "a search over the catalogue: half what a searched effect must gain"),
    Threshold("CORROBORATE_GAIN", 0.01, "-",
              "an effect an independent channel corroborates is accepted with this held-out "
              "gain ...",
              "the channel (a temperature, a static force) is evidence the force fit is not: "
              "the gain need only be real, not large"),
    Threshold("CORROBORATE_FACTOR", 2.0, "-",
              "... when its parameter lies within this factor of the channel's estimate",
              "the channels' estimates are rough (a thermal slope read off the temperature "
              "record, a gas force off the static points): a factor of two admits them and "
              "still tells a corroboration from a coincidence"),
    Threshold("DROP_GAIN", 0.5 * _GAIN, "-",
              "an accepted effect whose removal, once a later one is in, costs the held-out "
              "NRMSE less than this share stood in for the later one and is dropped",
              "half the acceptance gain: an effect that kept half its worth is still one"),
    Threshold("DROP_IN_SAMPLE", _GAIN, "-",
              "... and one whose removal raises the in-sample NRMSE by more than this share "
              "is clearly needed (no held-out fits spent on it)",
              "twice DROP_GAIN: an effect that costs this much in-sample is kept without "
              "spending the held-out fits on it"),
    Threshold("ALTERNATIVE_SHARE", 0.8, "-",
              "effects within this share of the winner's held-out gain are named as its "
              "alternatives", "within a fifth of the winner's gain the tests hardly tell the two "
              "apart: both are said"),
    Threshold("ALTERNATIVE_IN_SAMPLE", 1.05, "-",
              "... and those not judged held out whose in-sample NRMSE is within this factor "
              "of the winner's", "as ALTERNATIVE_SHARE, in-sample"),
    Threshold("CONFOUND_RHO", 0.9, "-",
              "two parameters correlated beyond this are said to be hardly separated by the "
              "tests (a caveat and an alternative)",
              "above 0.9 a parameter's standard error is more than twice what it would be "
              "alone (1 / sqrt(1 - rho^2) = 2.3)"),
    Threshold("BEAM_GAIN", 0.5 * _GAIN, "-",
              "the beam's second partial model is kept when its final held-out NRMSE is "
              "lower by this share", "a tie keeps the greedy search's model; the beam is off "
              "by default (in every case measured both branches ended in the same model)"),
    Threshold("UNEXPLAINED_MARGIN", 0.05, "-",
              "a final held-out NRMSE above this makes the diagnosis say where the structure "
              "is", "chosen: five per cent of the force range is the error a card is commonly used "
              "at without asking why"),
    Threshold("UNEXPLAINED_RHO", 0.9, "-",
              "... or an in-sample NRMSE above UNEXPLAINED_MARGIN with a residual this "
              "autocorrelated", "a residual this smooth is a shape, not noise"),
    Threshold("PROGRAMME_RATIO", 3.0, "-",
              "a held-out NRMSE above this many times the in-sample one (every test met, the "
              "unseen ones missed) is the test programme's, not a missing effect's",
              "a missing effect raises both figures alike; a programme whose tests do not "
              "overlap raises only the held-out one"),
    Threshold("COST_TIE", 1e-9, "-",
              "a fit replaces the best so far only when cheaper by more than this share",
              "a tie keeps the first start (the current fit): the result does not depend on "
              "rounding"),
    Threshold("YIELD_KNEE", 0.010, "m/s",
              "a hydraulic law's first knee below this with a step of force is a yield, and "
              "the other families are tried (family.YIELD_KNEE)",
              "an MR damper's pre-yield branch ends at a few mm/s (8.5 mm/s on the other "
              "lab's damper of issue 37); a hydraulic damper's blow-off knee is at tens of "
              "mm/s and above"),
    Threshold("FAMILY_GAIN", _GAIN, "-",
              "another family is chosen when it predicts the held-out cycles this much "
              "better than the hydraulic law (family.FAMILY_GAIN)",
              "as MIN_HOLDOUT_GAIN: a family is judged as an effect is"),
    Threshold("FRICTION_SHARE", 0.10, "-",
              "an MR-type model whose viscous branch carries under this share of its yield "
              "force at the top test speed describes a friction device "
              "(family.FRICTION_SHARE)",
              "a viscous branch under a tenth of the yield force at the top speed is a "
              "bearing's drag, not a damper's law"),
)

_BY_NAME = {t.name: t for t in THRESHOLDS}
MIN_HOLDOUT_GAIN = _BY_NAME["MIN_HOLDOUT_GAIN"].value
ACCURACY = _BY_NAME["ACCURACY"].value
IN_SAMPLE_GAIN = _BY_NAME["IN_SAMPLE_GAIN"].value
SCREEN_GAIN = _BY_NAME["SCREEN_GAIN"].value
IN_SAMPLE_KEEP = _BY_NAME["IN_SAMPLE_KEEP"].value
MIN_SCORE = _BY_NAME["MIN_SCORE"].value
LEADER_RATIO = _BY_NAME["LEADER_RATIO"].value
JUDGED = int(_BY_NAME["JUDGED"].value)
REFIT_STARTS = int(_BY_NAME["REFIT_STARTS"].value)
STRUCTURED_RHO = _BY_NAME["STRUCTURED_RHO"].value
REPLACE_TOLERANCE = _BY_NAME["REPLACE_TOLERANCE"].value
REPLACE_GAIN = _BY_NAME["REPLACE_GAIN"].value
COMPANION_GAIN = _BY_NAME["COMPANION_GAIN"].value
CORROBORATE_GAIN = _BY_NAME["CORROBORATE_GAIN"].value
CORROBORATE_FACTOR = _BY_NAME["CORROBORATE_FACTOR"].value
DROP_GAIN = _BY_NAME["DROP_GAIN"].value
DROP_IN_SAMPLE = _BY_NAME["DROP_IN_SAMPLE"].value
ALTERNATIVE_SHARE = _BY_NAME["ALTERNATIVE_SHARE"].value
ALTERNATIVE_IN_SAMPLE = _BY_NAME["ALTERNATIVE_IN_SAMPLE"].value
CONFOUND_RHO = _BY_NAME["CONFOUND_RHO"].value
BEAM_GAIN = _BY_NAME["BEAM_GAIN"].value
UNEXPLAINED_MARGIN = _BY_NAME["UNEXPLAINED_MARGIN"].value
UNEXPLAINED_RHO = _BY_NAME["UNEXPLAINED_RHO"].value
PROGRAMME_RATIO = _BY_NAME["PROGRAMME_RATIO"].value
COST_TIE = _BY_NAME["COST_TIE"].value
YIELD_KNEE = _BY_NAME["YIELD_KNEE"].value
FAMILY_GAIN = _BY_NAME["FAMILY_GAIN"].value
FRICTION_SHARE = _BY_NAME["FRICTION_SHARE"].value

def table() -> str:
    """The thresholds as a Markdown table (docs/diagnosis.md, "The search's thresholds")."""
    rows = ["| threshold | value | unit | decides | why this value |", "|---|---|---|---|---|"]
    for t in THRESHOLDS:
        rows.append(f"| `{t.name}` | {t.value:g} | {t.unit} | {t.rule} | {t.why} |")
    return "\n".join(rows) + "\n"


if __name__ == "__main__":  # pragma: no cover - prints the docs' table
    print(table(), end="")
