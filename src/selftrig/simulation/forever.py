"""Long closed loops with a tail (issue #12): transient and steady state against periodic.

:func:`run_forever` runs a controller with a tail for many steps past the horizon and pools
:func:`~selftrig.simulation.metrics.phase_metrics` over the runs; with a periodic reference
(the same controller with ``max_hold = 1``, a new input every step) it also reports the
ratio of the steady-state inter-sampling times and costs per step.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from selftrig.errors import InvalidInputError
from selftrig.simulation.closed_loop import simulate
from selftrig.simulation.metrics import aggregate_phases

if TYPE_CHECKING:
    from selftrig.control.base import Controller
    from selftrig.simulation.disturbances import DisturbanceModel
    from selftrig.systems import Problem

__all__ = ["run_forever"]


def run_forever(controller: Controller, problem: Problem, disturbance: DisturbanceModel, *,
                runs: int, steps: int, seed: int = 0, periodic: Controller | None = None,
                periodic_runs: int | None = None) -> dict[str, Any]:
    """Run ``runs`` closed loops of ``steps`` steps (``stop="never"``) and pool the phases.

    Parameters
    ----------
    controller : Controller
        A controller with a tail (``controller.tail.T`` splits transient and steady state).
    problem : Problem
        The problem the controller was built for (its W_k bound the disturbances).
    disturbance : DisturbanceModel
        How each run draws w_k (e.g. :class:`~selftrig.simulation.Uniform`).
    runs, steps : int
        Number of closed loops (>= 1) and simulated steps per loop (>= 1, may exceed N).
    seed : int
        Run i uses ``np.random.default_rng([seed, i])`` (the periodic reference the same).
    periodic : Controller, optional
        The periodic reference (e.g. the same controller with ``max_hold=1``).
    periodic_runs : int, optional
        Runs of the reference (default ``runs``).

    Returns
    -------
    dict
        :func:`~selftrig.simulation.metrics.aggregate_phases` of the runs, plus
        ``periodic`` (the same for the reference) and ``steady_ratio``:
        ``{"inter_sampling": mean steady inter-sampling time / the reference's,
        "cost_per_step": steady cost per step / the reference's}`` when a reference is
        given.

    Raises
    ------
    InvalidInputError
        If ``controller`` has no tail, or ``runs`` / ``steps`` are not positive integers.

    Notes
    -----
    Cost: ``runs * steps`` simulated steps (about 0.1 ms each on the fused scalar path).
    """
    tail = getattr(controller, "tail", None)
    if tail is None:
        raise InvalidInputError("`controller` must have a tail (SelfTriggeredController(..., "
                                "tail=...)) to run for ever")
    for name, v in (("runs", runs), ("steps", steps)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise InvalidInputError(f"`{name}` must be an integer >= 1; got {v!r}")

    def batch(ctrl: Controller, n: int) -> dict[str, Any]:
        recs = [simulate(ctrl, problem, disturbance, np.random.default_rng([seed, i]),
                         stop="never", max_steps=steps) for i in range(n)]
        return aggregate_phases(recs, tail.T)

    out = batch(controller, runs)
    out["steps_per_run"] = steps
    if periodic is not None:
        ref = batch(periodic, runs if periodic_runs is None else int(periodic_runs))
        out["periodic"] = ref
        a, b = out["steady"], ref["steady"]
        out["steady_ratio"] = {
            "inter_sampling": (a["mean_inter_sampling_time"] / b["mean_inter_sampling_time"]
                               if a["mean_inter_sampling_time"] and
                               b["mean_inter_sampling_time"] else None),
            "cost_per_step": (a["cost_per_step"] / b["cost_per_step"]
                              if a["cost_per_step"] and b["cost_per_step"] else None)}
    return out
