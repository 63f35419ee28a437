"""The search's rules: every decision the effect search takes, each a pure function of the
figures it decides on; the thresholds they use are one table,
:data:`~dampfit.fitting.diagnosis.thresholds.THRESHOLDS`.

A gain is a relative change of an NRMSE (dimensionless): ``1 - after / before``.  The stages
of :class:`~dampfit.fitting.diagnosis.search.EffectSearch` (propose, judge, accept, prune)
gather the figures and call these rules; the rules hold no state and fit nothing, so each is
shown deciding in ``tests/fitting/test_search_rules.py``.
"""
from __future__ import annotations

import math

from dampfit.fitting.diagnosis.thresholds import (  # noqa: F401  (the table's constants)
    THRESHOLDS, Threshold, table, MIN_HOLDOUT_GAIN, ACCURACY, IN_SAMPLE_GAIN, SCREEN_GAIN,
    IN_SAMPLE_KEEP, MIN_SCORE, LEADER_RATIO, JUDGED, REFIT_STARTS, STRUCTURED_RHO,
    REPLACE_TOLERANCE, REPLACE_GAIN, COMPANION_GAIN, CORROBORATE_GAIN, CORROBORATE_FACTOR,
    DROP_GAIN, DROP_IN_SAMPLE, ALTERNATIVE_SHARE, ALTERNATIVE_IN_SAMPLE, CONFOUND_RHO,
    BEAM_GAIN, UNEXPLAINED_MARGIN, UNEXPLAINED_RHO, PROGRAMME_RATIO, COST_TIE, YIELD_KNEE,
    FAMILY_GAIN, FRICTION_SHARE)

# an exhaustive step leaves these out unless the residual description names them: a law of
# another form replaces the law (it is the residual's shape that asks for it) and costs ten
# refits' time
EXHAUSTIVE_SKIP = ("law_shape",)
# ... and refits these in full without a screen: the law, held, imitates a friction's step
EXHAUSTIVE_FULL = ("friction",)
# the parameters of a valve: identify() stages its threshold over its own grid (no screen)
VALVE_PARAMS = frozenset({"t_open", "x_h"})


def gain(after: float, before: float) -> float:
    """The relative gain ``1 - after / before`` of an NRMSE (0 when ``before`` is not
    positive).

    Parameters
    ----------
    after, before : float
        NRMSE with and without (dimensionless).
    """
    return 1.0 - after / before if before > 0 else 0.0


# -- stopping ---------------------------------------------------------------------------------
def within_accuracy(holdout: float, accuracy: float = ACCURACY) -> bool:
    """The search stops: the held-out NRMSE is below the bench's force accuracy (a further
    effect would fit the load cell).

    Parameters
    ----------
    holdout : float
        The current model's held-out NRMSE.
    accuracy : float
        The bench's force accuracy (NRMSE).
    """
    return holdout < accuracy


def structured(rho: float, effects_left: bool, holdout: float,
               accuracy: float = ACCURACY) -> bool:
    """A step whose leaders failed goes on exhaustively: the residual is structured (lag-1
    autocorrelation above :data:`STRUCTURED_RHO`), an effect is left to take it, and the
    model is not yet within the force accuracy.

    Parameters
    ----------
    rho : float
        The residual's lag-1 autocorrelation.
    effects_left : bool
        Whether a catalogue effect not yet in the model remains.
    holdout : float
        The current held-out NRMSE.
    accuracy : float
        The bench's force accuracy (NRMSE).
    """
    return effects_left and rho > STRUCTURED_RHO and not within_accuracy(holdout, accuracy)


# -- proposing --------------------------------------------------------------------------------
def needs_screen(screened: bool, name: str, params, exhaustive: bool) -> bool:
    """Whether an effect is screened (its own parameters fitted with the model held) before a
    full refit: when its catalogue entry says so, and in an exhaustive step every effect but
    a valve (identify() stages its threshold) and those of :data:`EXHAUSTIVE_FULL`.

    Parameters
    ----------
    screened : bool
        The catalogue's ``Effect.screen``.
    name : str
        The effect's name.
    params : iterable of str
        Its parameters.
    exhaustive : bool
        Whether this step refits every remaining effect.
    """
    return screened or (exhaustive and name not in EXHAUSTIVE_FULL
                        and not VALVE_PARAMS & set(params))


def screen_passes(in_sample_gain: float) -> bool:
    """A screened effect goes on to a full refit when its screen gains :data:`SCREEN_GAIN`
    in-sample.

    Parameters
    ----------
    in_sample_gain : float
        The screen's in-sample gain.
    """
    return in_sample_gain >= SCREEN_GAIN


def refitted(scores: list[dict], passes, exhaustive: bool, refit_top: int,
             named=()) -> list[dict]:
    """The effects a step refits: the best-scoring ones (score at least :data:`MIN_SCORE`,
    at most ``refit_top``) that pass their screen, a clear leader (:data:`LEADER_RATIO`
    times the runner-up) alone; in an exhaustive step every one that passes its screen (the
    :data:`EXHAUSTIVE_SKIP` ones only when named).  The named causes are added by the caller.

    Parameters
    ----------
    scores : list of dict
        The score test's result per candidate (``effect``, ``score``), best first.
    passes : callable
        ``passes(name) -> bool``: its screen (called in order; it may record why not).
    exhaustive : bool
        Whether this step refits every remaining effect.
    refit_top : int
        Refits at most (not exhaustive).
    named : collection of str
        The causes the residual description names this step.
    """
    top = []
    for s in scores:
        if not exhaustive and (s["score"] < MIN_SCORE or len(top) >= refit_top):
            break
        if exhaustive and s["effect"] in EXHAUSTIVE_SKIP and s["effect"] not in named:
            continue
        if passes(s["effect"]):
            top.append(s)
    if not exhaustive and len(top) > 1 and top[0]["score"] > LEADER_RATIO * top[1]["score"]:
        top = top[:1]
    return top


# -- judging ----------------------------------------------------------------------------------
def judge_or_not(rank: int, name_named: bool, named: dict, in_sample_gain: float,
                 exhaustive: bool) -> str:
    """Whether a refitted effect is judged on held-out tests: ``"judge"``, ``"rank"`` (below
    the :data:`JUDGED` best in-sample, not named, not exhaustive), ``"named_short"`` (a named
    cause, neither a replacement nor corroborated, under :data:`IN_SAMPLE_GAIN` in-sample:
    rejected with that figure) or ``"short"`` (not named, under it: not judged).

    Parameters
    ----------
    rank : int
        Its rank among the step's refits by in-sample NRMSE (0 the best).
    name_named : bool
        Whether the residual description names its name (in this form or another: a
        named cause is judged in both its forms).
    named : dict
        The residual description's entry for this form of it ({} when not named).
    in_sample_gain : float
        Its in-sample gain over the current model.
    exhaustive : bool
        Whether this step refits every remaining effect.
    """
    if rank >= JUDGED and not name_named and not exhaustive:
        return "rank"
    if in_sample_gain >= IN_SAMPLE_GAIN:
        return "judge"
    if named and (named.get("replaces") or named.get("corroborate")):
        return "judge"
    return "named_short" if named else "short"


def corroborated(holdout: float, current: float, value: float | None,
                 expected: float | None) -> bool:
    """An effect an independent channel corroborates: its parameter within
    :data:`CORROBORATE_FACTOR` of the channel's estimate and a held-out gain of
    :data:`CORROBORATE_GAIN`.

    Parameters
    ----------
    holdout : float
        Its held-out NRMSE.
    current : float
        The current model's.
    value : float or None
        Its fitted parameter.
    expected : float or None
        The channel's estimate of it.
    """
    if gain(holdout, current) < CORROBORATE_GAIN or value is None or not expected or \
            expected <= 0:
        return False
    return 1.0 / CORROBORATE_FACTOR <= value / expected <= CORROBORATE_FACTOR


def within_replace_tolerance(holdout: float, current: float) -> bool:
    """A replacement predicts within :data:`REPLACE_TOLERANCE` of the step law it replaces.

    Parameters
    ----------
    holdout : float
        The replacement's held-out NRMSE.
    current : float
        The step law's.
    """
    return holdout <= (1.0 + REPLACE_TOLERANCE) * current


def replacement_passes(holdout: float, current: float, linear: float | None) -> bool:
    """A physical element in place of the law's step is accepted when it predicts within
    :data:`REPLACE_TOLERANCE` of the step law and gains :data:`REPLACE_GAIN` over the law
    with the step held out of it.

    Parameters
    ----------
    holdout : float
        The replacement's held-out NRMSE.
    current : float
        The step law's (the current model's).
    linear : float or None
        The law's with the step held out of it (None: not measured).
    """
    return within_replace_tolerance(holdout, current) and linear is not None and \
        gain(holdout, linear) >= REPLACE_GAIN


def pair_passes(joint: float, winner: float, alone: float, linear: float | None) -> bool:
    """A replacement that failed alone is accepted together with the step's winner when the
    pair predicts within :data:`REPLACE_TOLERANCE` of the winner on the law's step, better
    than the replacement alone, and the replacement alone gains :data:`REPLACE_GAIN` over the
    law with the step held out of it.

    Parameters
    ----------
    joint : float
        The pair's held-out NRMSE.
    winner : float
        The winner's, on the law's step.
    alone : float
        The replacement's alone.
    linear : float or None
        The law's with the step held out of it.
    """
    return joint <= (1.0 + REPLACE_TOLERANCE) * winner and joint < alone and \
        (linear or 0.0) * (1.0 - REPLACE_GAIN) >= alone


def companion_kept(joint: float, alone: float) -> bool:
    """The free play tried beside an accepted replacement is kept when it gains
    :data:`COMPANION_GAIN` held out.

    Parameters
    ----------
    joint : float
        Held-out NRMSE with the play.
    alone : float
        Without it.
    """
    return gain(joint, alone) >= COMPANION_GAIN


# -- accepting --------------------------------------------------------------------------------
def accepted(holdout: float, current: float, nrmse: float, nrmse_before: float,
             replacing: bool = False, corroborated_: bool = False) -> bool:
    """The step's winner is accepted: a replacement that passes, a corroborated cause, or an
    effect that gains :data:`MIN_HOLDOUT_GAIN` held out and keeps the in-sample NRMSE within
    :data:`IN_SAMPLE_KEEP` of before.

    Parameters
    ----------
    holdout, current : float
        Its held-out NRMSE and the current model's.
    nrmse, nrmse_before : float
        Its in-sample NRMSE and the current model's.
    replacing : bool
        It passed :func:`replacement_passes`.
    corroborated_ : bool
        It passed :func:`corroborated`.

    Examples
    --------
    >>> from dampfit.fitting.diagnosis.rules import accepted
    >>> accepted(holdout=0.08, current=0.10, nrmse=0.05, nrmse_before=0.06)   # 20 % held out
    True
    >>> accepted(holdout=0.095, current=0.10, nrmse=0.05, nrmse_before=0.06)  # 5 %: no
    False
    """
    return replacing or corroborated_ or (gain(holdout, current) >= MIN_HOLDOUT_GAIN
                                          and nrmse <= IN_SAMPLE_KEEP * nrmse_before)


def alternatives(winner: str, winner_gain: float, judged: list[tuple], unjudged: list[tuple],
                 winner_nrmse: float) -> list[str]:
    """The effects named as the winner's alternatives: those judged whose held-out gain is
    above :data:`ALTERNATIVE_SHARE` of the winner's, and those not judged whose in-sample
    NRMSE is within :data:`ALTERNATIVE_IN_SAMPLE` of the winner's.

    Parameters
    ----------
    winner : str
        The winner's name.
    winner_gain : float
        Its held-out gain.
    judged : list of (str, float)
        The other judged effects' names and held-out gains.
    unjudged : list of (str, float)
        The refitted effects not judged: names and in-sample NRMSE.
    winner_nrmse : float
        The winner's in-sample NRMSE.
    """
    out = [n for n, g in judged if g > ALTERNATIVE_SHARE * winner_gain]
    out += [n for n, e in unjudged if e < winner_nrmse * ALTERNATIVE_IN_SAMPLE and n not in out]
    return [n for n in out if n != winner]


def confounded(rho: float) -> bool:
    """Two parameters the tests hardly separate: ``|rho| >= CONFOUND_RHO``.

    Parameters
    ----------
    rho : float
        Their correlation.
    """
    return abs(rho) >= CONFOUND_RHO


def second_branch_wins(ho_first: float, ho_second: float, found: bool,
                       accuracy: float = ACCURACY) -> bool:
    """The beam's rule: the second partial model replaces the first only when it found
    something, its final held-out NRMSE is lower by :data:`BEAM_GAIN` (a tie keeps the
    greedy search's model), and the first is not already within the bench's force accuracy
    (below it a gain is the load cell's noise: a gas stiffness and a delay that cancel at one
    frequency won 14 % of a 0.46 % error).

    Parameters
    ----------
    ho_first, ho_second : float
        The two branches' final held-out NRMSE (dimensionless).
    found : bool
        Whether the second branch accepted any effect.
    accuracy : float
        The bench's force accuracy (NRMSE).
    """
    return (found and math.isfinite(ho_second) and ho_first >= accuracy
            and ho_second < (1.0 - BEAM_GAIN) * ho_first)


def branch_candidate(holdout: float, current: float, nrmse: float, nrmse_before: float,
                     named: bool) -> bool:
    """A runner-up that starts the beam's second branch: not named, and it passes the
    acceptance rule on its own.

    Parameters
    ----------
    holdout, current : float
        Its held-out NRMSE and the current model's.
    nrmse, nrmse_before : float
        Its in-sample NRMSE and the current model's.
    named : bool
        Whether the residual description named it.
    """
    return not named and accepted(holdout, current, nrmse, nrmse_before)


# -- pruning ----------------------------------------------------------------------------------
def clearly_needed(nrmse_without: float, nrmse_with: float,
                   accuracy: float = ACCURACY) -> bool:
    """An accepted effect whose removal raises the in-sample NRMSE by more than
    :data:`DROP_IN_SAMPLE` (and above the force accuracy) is clearly needed: no held-out fits
    are spent on checking it.

    Parameters
    ----------
    nrmse_without, nrmse_with : float
        In-sample NRMSE without the effect and with it.
    accuracy : float
        The bench's force accuracy (NRMSE).
    """
    return nrmse_without > (1.0 + DROP_IN_SAMPLE) * nrmse_with and nrmse_without > accuracy


def stood_in(holdout_without: float, holdout_with: float) -> bool:
    """An earlier effect stood in for a later one (and is dropped) when its removal costs the
    held-out NRMSE less than :data:`DROP_GAIN`: ``1 - with / without < DROP_GAIN``.

    Parameters
    ----------
    holdout_without, holdout_with : float
        Held-out NRMSE without the earlier effect and with it.
    """
    loss = 1.0 - holdout_with / holdout_without if holdout_without > 0 else 0.0
    return loss < DROP_GAIN


def cheaper(cost: float, best: float | None) -> bool:
    """A fit replaces the best so far only when cheaper by more than :data:`COST_TIE`.

    Parameters
    ----------
    cost : float
        Its cost.
    best : float or None
        The best so far (None: none yet).
    """
    return best is None or cost < best * (1.0 - COST_TIE)


# -- the verdict ------------------------------------------------------------------------------
def unexplained_kind(holdout: float, nrmse: float, rho: float) -> str | None:
    """What a final model's error says: ``"programme"`` (it meets every test it sees and
    misses the unseen ones: held-out above :data:`UNEXPLAINED_MARGIN` and
    :data:`PROGRAMME_RATIO` times the in-sample figure, which is below the margin),
    ``"structure"`` (held-out above the margin, or in-sample above it with a residual
    autocorrelated above :data:`UNEXPLAINED_RHO`), else None.

    Parameters
    ----------
    holdout, nrmse : float
        Final held-out and in-sample NRMSE.
    rho : float
        The residual's lag-1 autocorrelation.
    """
    if holdout > UNEXPLAINED_MARGIN and nrmse < UNEXPLAINED_MARGIN and \
            holdout > PROGRAMME_RATIO * nrmse:
        return "programme"
    if holdout > UNEXPLAINED_MARGIN or (nrmse > UNEXPLAINED_MARGIN and rho > UNEXPLAINED_RHO):
        return "structure"
    return None


def family_chosen(holdout: float, hydraulic: float) -> bool:
    """Another device family is chosen when it predicts the held-out cycles more than
    :data:`FAMILY_GAIN` better than the hydraulic law.

    Parameters
    ----------
    holdout : float
        The family's held-out NRMSE.
    hydraulic : float
        The hydraulic law's.
    """
    return math.isfinite(holdout) and holdout < (1.0 - FAMILY_GAIN) * hydraulic
