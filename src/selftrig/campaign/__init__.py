"""Campaigns: many independent jobs in parallel, results appended durably.

Typical use::

    jobs = expand_grid(seeds=range(100), initial_states=[[10, -2]],
                       disturbance_models=["uniform"], axes={"method": ["alg1", "rstmpc"]})
    summary = run_campaign(jobs, my_worker, "runs.jsonl", workers=2, resume=True)
    table = aggregate_records(read_records("runs.jsonl"), group_by="method")

``my_worker`` is a top-level function ``fn(job: dict) -> dict`` that seeds its randomness
with :func:`job_rng`. Dask clusters are used with ``scheduler=<address or Client>``
(``pip install selftrig[dask]``).

SIGINT/SIGTERM stop a campaign within a fraction of a second plus the worker shutdown: the
finished records are written, the workers are killed and :class:`CampaignInterrupted`
(a ``KeyboardInterrupt``, ``exit_code`` 130 or 143) is raised; ``resume=True`` continues.
``manifest=`` stores what defines the campaign; resuming with another one raises
:class:`selftrig.errors.CampaignMismatchError`.
"""

from selftrig.campaign.records import (
    MetricsFn,
    RecordWriter,
    aggregate_records,
    mean_metrics,
    read_records,
)
from selftrig.campaign.runner import (
    CampaignInterrupted,
    CampaignSummary,
    WorkerFn,
    execute_job,
    run_campaign,
)
from selftrig.campaign.spec import (
    DEFAULT_SEED_POLICY,
    CampaignSpec,
    expand_grid,
    job_rng,
    make_job_id,
    to_jsonable,
)

__all__ = [
    "DEFAULT_SEED_POLICY",
    "CampaignInterrupted",
    "CampaignSpec",
    "CampaignSummary",
    "MetricsFn",
    "RecordWriter",
    "WorkerFn",
    "aggregate_records",
    "execute_job",
    "expand_grid",
    "job_rng",
    "make_job_id",
    "mean_metrics",
    "read_records",
    "run_campaign",
    "to_jsonable",
]
