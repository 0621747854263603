"""The same tuning budget for every controller (docs/rivals.md, "Tuning"): one optimiser,
Optuna's TPE sampler (seeded with the study seed), and the same number of trials per
controller, each trial one parameter set judged by the closed-loop runs of the whole training
set, so that every controller gets ``trials x len(training set)`` closed-loop evaluations.

The cost of a trial is the mean over the training runs of

    J = rms_y / 0.02 m + rms_theta / 2 deg + 0.01 tv_omega / (v/R),

the RMS errors in units of the settling tolerances (docs/design.md, "Metrics") and a small
price on actuator effort in units of the largest turn rate, so that a law cannot buy accuracy
with unbounded chattering.  A run that fails (a refused parameter set, a failed co-simulation)
costs :data:`FAILED_COST`.

The search spaces (:data:`SPACES`) are each law's free parameters over ranges wide enough to
hold its usual tunings; the iSM's p and q stay inside its admissible region (eq. 13, 18 and the
corrected Theorem 1's q >= p, p up to the largest that eq. 10 admits on the benchmark's paths),
so that every iSM trial carries its guarantee; phi is its boundary layer (0: the sign law).
The studies are stored in ``tuning.log`` (Optuna's journal file storage), so an interrupted tuning
resumes with the trials it completed (and the training runs are in ``training.csv``).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path

from ...experiments.metrics import THETA_TOL, Y_TOL
from .spec import DESIGN, ism_p_range

__all__ = ["SPACES", "FAILED_COST", "trial_cost", "suggest", "tune"]

#: cost of a failed training run (a good run costs a few units)
FAILED_COST = 1e3
TV_WEIGHT = 0.01


def _ism(trial) -> dict:
    lo, hi = ism_p_range()
    p = trial.suggest_float("p", lo, hi)
    # q in [p, q_max] of eq. (18) with the corrected q >= p, as a fraction of that interval so
    # that the space is a box for the sampler
    q_hi = (1.0 - DESIGN.d2_bar) / (1.0 + DESIGN.d1_bar)
    q = p + trial.suggest_float("q_fraction", 0.0, 1.0) * (q_hi - p)
    return {"p": p, "q": q, "phi": trial.suggest_float("phi", 0.0, 0.2)}


SPACES: dict[str, Callable] = {
    "ism": _ism,
    "pure-pursuit": lambda t: {"lookahead": t.suggest_float("lookahead", 0.05, 3.0),
                               "lookahead_gain": t.suggest_float("lookahead_gain", 0.0, 2.0)},
    "stanley": lambda t: {"k": t.suggest_float("k", 0.05, 20.0, log=True),
                          "k_soft": t.suggest_float("k_soft", 0.0, 1.0),
                          "wheelbase": t.suggest_float("wheelbase", 0.05, 2.0, log=True)},
    "rear-wheel": lambda t: {"k_e": t.suggest_float("k_e", 0.05, 50.0, log=True),
                             "k_psi": t.suggest_float("k_psi", 0.05, 20.0, log=True)},
    # r_u = 1: only the ratios of the weights change the gains
    "lqr": lambda t: {"q_y": t.suggest_float("q_y", 1e-1, 1e5, log=True),
                      "q_psi": t.suggest_float("q_psi", 1e-3, 1e4, log=True), "r_u": 1.0,
                      "t_preview": t.suggest_float("t_preview", 0.0, 1.0)},
}


def trial_cost(row: dict) -> float:
    """J of one training run's row (the module docstring)."""
    if row.get("error"):
        return FAILED_COST
    return (row["rms_y"] / Y_TOL + row["rms_theta"] / THETA_TOL
            + TV_WEIGHT * row["tv_omega"] / (DESIGN.v / DESIGN.R))


def suggest(controller: str, trial) -> dict:
    if controller not in SPACES:
        raise ValueError(f"no search space for controller {controller!r}; known: {', '.join(SPACES)}")
    return SPACES[controller](trial)


def tune(controller: str, evaluate: Callable[[dict], list[dict]], trials: int, storage: Path,
         study_seed: int, study_name: str, progress: Callable[[str], None] | None = print) -> dict:
    """Run the trials of ``controller`` not yet in ``storage`` and return the best parameter
    set (with its cost and trial count).  ``evaluate(params)`` returns the rows of the
    training runs of one parameter set."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    study = optuna.create_study(study_name=study_name,
                                storage=JournalStorage(JournalFileBackend(str(storage))),
                                load_if_exists=True, direction="minimize",
                                sampler=optuna.samplers.TPESampler(seed=study_seed))
    done = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    left = max(0, trials - len(done))
    if progress is not None:
        progress(f"tuning {controller}: {len(done)} of {trials} trials in {storage.name}, "
                 f"{left} to run")

    def objective(trial) -> float:
        params = suggest(controller, trial)
        rows = evaluate(params)
        cost = sum(trial_cost(r) for r in rows) / len(rows)
        trial.set_user_attr("params", json.dumps(params, sort_keys=True))
        trial.set_user_attr("failed_runs", sum(bool(r.get("error")) for r in rows))
        if progress is not None:
            progress(f"  {controller} trial {trial.number + 1}/{trials}: J = {cost:.4g}")
        return cost if math.isfinite(cost) else FAILED_COST

    if left:
        study.optimize(objective, n_trials=left)
    complete = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    best = min(complete[:trials], key=lambda t: t.value)
    return {"params": json.loads(best.user_attrs["params"]), "cost": float(best.value),
            "trials": len(complete[:trials]), "failed_runs": int(best.user_attrs["failed_runs"])}
