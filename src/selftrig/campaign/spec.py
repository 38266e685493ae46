"""Campaign jobs: JSON-serialisable parameter dicts with stable identifiers.

A *job* is a plain ``dict`` of JSON-serialisable parameters plus a ``"job_id"`` string that
names it uniquely and stably (the same parameters always give the same id), so that an
interrupted campaign can be resumed by skipping the ids already recorded.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from itertools import product
from typing import Any

import numpy as np

from selftrig.errors import InvalidInputError

__all__ = [
    "DEFAULT_SEED_POLICY",
    "CampaignSpec",
    "expand_grid",
    "job_rng",
    "make_job_id",
    "to_jsonable",
]

DEFAULT_SEED_POLICY = (
    "Each job carries an integer `seed`; the worker seeds its own numpy Generator with "
    "numpy.random.default_rng(job['seed']) and uses no global random state. Jobs that share a "
    "seed share the disturbance realisation (common random numbers across methods and initial "
    "states)."
)

_SCALAR_TYPES = (str, int, float, bool, type(None))


def to_jsonable(value: Any, name: str = "value") -> Any:
    """Return a copy of ``value`` built from JSON types only.

    numpy arrays become nested lists and numpy scalars become Python scalars; tuples become
    lists. Non-finite floats are kept (Python's ``json`` writes them as ``NaN``/``Infinity``).

    Parameters
    ----------
    value : object
        Nested dicts, lists, tuples, scalars and numpy arrays.
    name : str
        Argument name used in error messages.

    Returns
    -------
    object
        The converted value.

    Raises
    ------
    InvalidInputError
        If a component has no JSON representation or a dict key is not a string.
    """
    if isinstance(value, bool | type(None) | str | int):
        return value
    if isinstance(value, float):
        return float(value)
    if isinstance(value, np.generic):
        return to_jsonable(value.item(), name)
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist(), name)
    if isinstance(value, Mapping):
        out: dict[str, Any] = {}
        for key, item in value.items():
            if not isinstance(key, str):
                raise InvalidInputError(
                    f"`{name}` has a non-string key {key!r}; JSON objects need string keys"
                )
            out[key] = to_jsonable(item, f"{name}[{key!r}]")
        return out
    if isinstance(value, list | tuple):
        return [to_jsonable(item, f"{name}[{i}]") for i, item in enumerate(value)]
    raise InvalidInputError(
        f"`{name}` is not JSON-serialisable: got {type(value).__name__}"
    )


def _label(value: Any, index: int) -> str:
    """Short, stable text for one grid coordinate: the value if scalar, else its index."""
    if isinstance(value, Mapping) and isinstance(value.get("name"), str):
        return str(value["name"])
    if isinstance(value, float):
        # repr round-trips floats exactly, so two distinct values never share a label
        return repr(value) if math.isfinite(value) else str(value)
    if isinstance(value, _SCALAR_TYPES):
        return str(value)
    return str(index)


def make_job_id(params: Mapping[str, Any], keys: Sequence[str] | None = None) -> str:
    """Return the stable identifier ``"k1=v1,k2=v2,..."`` of a parameter dict.

    Parameters
    ----------
    params : Mapping
        Job parameters; only scalar values (str, int, float, bool, None) may be named in
        ``keys``.
    keys : sequence of str, optional
        Keys to include, in this order. Default: every scalar-valued key, sorted.

    Returns
    -------
    str
        The identifier.

    Raises
    ------
    InvalidInputError
        If a requested key is missing or its value is not a scalar.
    """
    if keys is None:
        keys = sorted(k for k, v in params.items() if isinstance(v, _SCALAR_TYPES))
    parts = []
    for key in keys:
        if key not in params:
            raise InvalidInputError(f"`params` has no key {key!r} named in `keys`")
        value = params[key]
        if not isinstance(value, _SCALAR_TYPES):
            raise InvalidInputError(
                f"`params[{key!r}]` must be a scalar to appear in a job id; "
                f"got {type(value).__name__}"
            )
        parts.append(f"{key}={_label(value, 0)}")
    return ",".join(parts)


def expand_grid(
    seeds: Iterable[int],
    initial_states: Iterable[Any],
    disturbance_models: Iterable[str | Mapping[str, Any]],
    *,
    axes: Mapping[str, Iterable[Any]] | None = None,
    constants: Mapping[str, Any] | None = None,
) -> list[dict[str, Any]]:
    """Return the full factorial grid of jobs, each with a stable ``job_id``.

    Each job has the keys ``seed`` (int), ``x0`` (list of floats), ``x0_index`` (int),
    ``dist`` (model name) and, for a disturbance model given as a mapping, ``dist_params``;
    then one key per extra axis and the ``constants``. The id is
    ``"seed=3,x0=1,dist=uniform[,axis=value...]"``; vectors and other non-scalar axis values
    are named by their index, mappings with a ``"name"`` entry by that name.

    Parameters
    ----------
    seeds : iterable of int
        Random seeds (see :data:`DEFAULT_SEED_POLICY`).
    initial_states : iterable of array_like
        Initial states; each is stored as a list of floats.
    disturbance_models : iterable of str or mapping
        Model names, or mappings with at least a ``"name"`` key (other entries become
        ``dist_params``).
    axes : mapping of str to iterable, optional
        Further grid axes, e.g. ``{"method": ["alg1", "rstmpc"]}``, in insertion order.
    constants : mapping, optional
        Parameters copied into every job; not part of the id.

    Returns
    -------
    list of dict
        ``len(seeds) * len(initial_states) * len(disturbance_models) * prod(len(axis))`` jobs,
        seeds varying slowest.

    Raises
    ------
    InvalidInputError
        On an empty axis, a non-integer seed, a non-finite initial state, a key clash, a value
        that is not JSON-serialisable, or two jobs with the same id.
    """
    seed_list = list(seeds)
    for i, seed in enumerate(seed_list):
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
            raise InvalidInputError(f"`seeds[{i}]` must be an int; got {type(seed).__name__}")
    x0_list = []
    for i, x0 in enumerate(initial_states):
        arr = np.asarray(x0, dtype=np.float64).reshape(-1)
        if not np.all(np.isfinite(arr)):
            raise InvalidInputError(f"`initial_states[{i}]` contains NaN or inf")
        x0_list.append(arr.tolist())
    dist_list: list[tuple[str, dict[str, Any] | None]] = []
    for i, model in enumerate(disturbance_models):
        if isinstance(model, str):
            dist_list.append((model, None))
        elif isinstance(model, Mapping) and isinstance(model.get("name"), str):
            extra = {k: v for k, v in model.items() if k != "name"}
            dist_list.append((model["name"], to_jsonable(extra, f"disturbance_models[{i}]")))
        else:
            raise InvalidInputError(
                f"`disturbance_models[{i}]` must be a str or a mapping with a str 'name'; "
                f"got {model!r}"
            )
    extra_axes = {k: list(v) for k, v in (axes or {}).items()}
    const = to_jsonable(dict(constants or {}), "constants")
    reserved = {"job_id", "seed", "x0", "x0_index", "dist", "dist_params"}
    for key in list(extra_axes) + list(const):
        if key in reserved:
            raise InvalidInputError(f"axis or constant name {key!r} is reserved")
    clash = set(extra_axes) & set(const)
    if clash:
        raise InvalidInputError(f"names {sorted(clash)} appear in both `axes` and `constants`")
    for name, values in [
        ("seeds", seed_list),
        ("initial_states", x0_list),
        ("disturbance_models", dist_list),
        *((f"axes[{k!r}]", v) for k, v in extra_axes.items()),
    ]:
        if not values:
            raise InvalidInputError(f"`{name}` is empty; the grid would have no jobs")

    axis_names = list(extra_axes)
    indexed_axes = [list(enumerate(extra_axes[k])) for k in axis_names]
    jobs: list[dict[str, Any]] = []
    seen: dict[str, int] = {}
    for seed, (ix, x0), (dist, dist_params), *rest in product(
        seed_list, enumerate(x0_list), dist_list, *indexed_axes
    ):
        job: dict[str, Any] = {"seed": int(seed), "x0": x0, "x0_index": ix, "dist": dist}
        if dist_params is not None:
            job["dist_params"] = dist_params
        parts = [f"seed={int(seed)}", f"x0={ix}", f"dist={dist}"]
        for name, (j, value) in zip(axis_names, rest, strict=True):
            job[name] = to_jsonable(value, f"axes[{name!r}][{j}]")
            parts.append(f"{name}={_label(value, j)}")
        job.update(const)
        job_id = ",".join(parts)
        if job_id in seen:
            raise InvalidInputError(
                f"two grid points share the job id {job_id!r} (jobs {seen[job_id]} and "
                f"{len(jobs)}); make the axis values distinct"
            )
        seen[job_id] = len(jobs)
        job["job_id"] = job_id
        jobs.append(job)
    return jobs


def job_rng(job: Mapping[str, Any]) -> np.random.Generator:
    """Return the numpy Generator a worker should use for ``job`` (the seed policy).

    Parameters
    ----------
    job : mapping
        A job with an integer ``"seed"`` (set by the campaign's seed policy).

    Returns
    -------
    numpy.random.Generator
        ``np.random.default_rng(job["seed"])``.

    Raises
    ------
    InvalidInputError
        If ``job`` has no integer ``"seed"``.
    """
    seed = job.get("seed")
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise InvalidInputError(f"`job['seed']` must be an int; got {seed!r}")
    return np.random.default_rng(seed)


@dataclass(frozen=True)
class CampaignSpec:
    """A named list of jobs plus the policy that makes them reproducible.

    Parameters
    ----------
    jobs : sequence of dict
        Jobs, each with a unique ``"job_id"`` string; all values JSON-serialisable.
    name : str
        Campaign name (metadata only).
    seed_policy : str
        How seeds map to random streams; written to the metadata sidecar.
    description : str
        Free text (metadata only).
    """

    jobs: tuple[dict[str, Any], ...]
    name: str = ""
    seed_policy: str = DEFAULT_SEED_POLICY
    description: str = ""
    _ids: tuple[str, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        jobs = tuple(
            to_jsonable(dict(job), f"jobs[{i}]") for i, job in enumerate(self.jobs)
        )
        ids: list[str] = []
        seen: set[str] = set()
        for i, job in enumerate(jobs):
            job_id = job.get("job_id")
            if not isinstance(job_id, str) or not job_id:
                raise InvalidInputError(f"`jobs[{i}]` needs a non-empty str 'job_id'")
            if job_id in seen:
                raise InvalidInputError(f"`jobs[{i}]` repeats the job id {job_id!r}")
            seen.add(job_id)
            ids.append(job_id)
        object.__setattr__(self, "jobs", jobs)
        object.__setattr__(self, "_ids", tuple(ids))

    @property
    def job_ids(self) -> tuple[str, ...]:
        """The job ids, in job order."""
        return self._ids

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-serialisable description (written to ``<out>.meta.json``)."""
        return {
            "name": self.name,
            "description": self.description,
            "seed_policy": self.seed_policy,
            "n_jobs": len(self.jobs),
            "jobs": [dict(job) for job in self.jobs],
        }
