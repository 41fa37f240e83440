"""A run whose energy ledger misses its bound, run again at half its step (docs/design.md, section 9.4).

Both ledgers are exact to the discrete truck but where MuJoCo's Euler step itself gains or loses energy that the
continuous truck would not: where a tire leaves the road or strikes it within a step (the spring's force, held over
the step, is 0 for the part of it in which the tire is already on the road), and where the complex model's tire
crosses a rough road's kinks (its normal turns within a step). That error falls with the step, so a run whose
ledger does not hold (:func:`mjsusp.sim.ledger.checked`) is run again at half its step, and again, up to its
spec's ``step_halvings`` times (default 3: 1 ms down to 0.125 ms; never below ``MIN_DT`` nor beyond ``MAX_STEPS``),
and its result is the first whose ledger holds, or the finest. Measured (passive, 20 m/s; ``|balance_residual|`` at
1, 0.5, 0.25 and 0.125 ms): a 0.3 m deep, 1 m long pothole, empty, ``limited``, 10 s: 4.4e-3, 1.3e-3, 4.8e-4,
1.1e-4; ISO D at 9 000 kg, complex model, 5 s: 2.9e-3, 1.5e-3, 5.1e-4, 1.0e-4; ISO E at 9 000 kg, complex model,
20 s (the tires off the road 8 s of it): 1.7e-3, 3.8e-6.

The summary's ``dt`` is the step the result ran at; its ``step`` says the step asked for (``requested``), the times
it was halved (``halvings``) and each coarser step's ``dt`` and ``balance_residual`` that missed (``missed``). The
result's ``spec`` is the spec asked for, so that :func:`mjsusp.sim.rollout.simulate` of it gives the same result
again. A run at its step with no halving whatever its ledger says is ``step_halvings=0``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

from mjsusp.core.errors import InputError
from mjsusp.sim.output import RunResult
from mjsusp.sim.spec import MIN_DT, RunSpec


def halved(spec: RunSpec, halvings: int) -> RunSpec | None:
    """``spec`` at its step halved ``halvings`` times, to run as it is (no halving of its own), or None where
    ``spec`` may not halve so often: beyond its ``step_halvings``, below ``MIN_DT``, or a run too large to hold."""
    if halvings > spec.step_halvings:
        return None
    finer = dataclasses.replace(spec, dt=spec.dt / 2**halvings, step_halvings=0)
    if finer.dt < MIN_DT:
        return None
    try:
        finer.check()  # e.g. more physics steps than a run may take
    except InputError:
        return None
    return finer


def misses(result: RunResult) -> bool:
    """Whether ``result``'s ledger breaks a promise (``ledger_holds``: every loss ≥ 0, the residual in bound)."""
    return not result.summary["energy"]["ledger_holds"]


def with_halved_steps(
    specs: Sequence[RunSpec], results: list[RunResult], rerun: Callable[[list[RunSpec]], list[RunResult]]
) -> list[RunResult]:
    """``results`` of ``specs`` (in their order), each whose ledger misses run again at half its step by ``rerun``
    (specs in, their results in order out: the runs of one halving together), until its ledger holds or it may
    halve no more (:func:`halved`); each result with the ``spec`` asked for and its summary's ``step``."""
    results = list(results)
    pending = [index for index, result in enumerate(results) if misses(result)]
    halvings = 0
    while pending:
        halvings += 1
        finer = {index: halved(specs[index], halvings) for index in pending}
        finer = {index: spec for index, spec in finer.items() if spec is not None}
        if not finer:
            break
        for index, result in zip(finer, rerun(list(finer.values()))):
            coarse = results[index].summary
            missed = coarse["step"]["missed"] + [
                {"dt": coarse["dt"], "balance_residual": coarse["energy"]["balance_residual"]}
            ]
            result.summary["step"] = {"requested": specs[index].dt, "halvings": halvings, "missed": missed}
            results[index] = RunResult(specs[index], result.trace, result.summary, result.columns)
        pending = [index for index in finer if misses(results[index])]
    return results
