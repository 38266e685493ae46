"""Tests of campaign job grids and ids."""

import numpy as np
import pytest

from selftrig.campaign import CampaignSpec, expand_grid, job_rng, make_job_id, to_jsonable
from selftrig.errors import InvalidInputError


def test_expand_grid_count_ids_and_params():
    """The grid is the full product, ids follow the documented format and are unique."""
    jobs = expand_grid(range(4), [[10.0, -2.0], np.array([1.0, 0.5])], ["uniform", "vertex"],
                       axes={"method": ["alg1", "rstmpc"]})
    assert len(jobs) == 4 * 2 * 2 * 2
    ids = [j["job_id"] for j in jobs]
    assert len(set(ids)) == len(ids)
    job = next(j for j in jobs if j["job_id"] == "seed=3,x0=1,dist=uniform,method=rstmpc")
    assert job["seed"] == 3
    assert job["x0"] == [1.0, 0.5]
    assert job["x0_index"] == 1
    assert job["method"] == "rstmpc"


def test_expand_grid_is_stable():
    """The same arguments give the same ids in the same order."""
    args = (range(3), [[0.0], [1.0]], [{"name": "uniform", "scale": 0.5}])
    a, b = expand_grid(*args), expand_grid(*args)
    assert a == b
    assert a[0]["dist"] == "uniform"
    assert a[0]["dist_params"] == {"scale": 0.5}


def test_expand_grid_constants_not_in_id():
    """Constants are copied into every job but not into the id."""
    jobs = expand_grid([0], [[0.0]], ["uniform"], constants={"horizon": 10})
    assert jobs[0]["horizon"] == 10
    assert "horizon" not in jobs[0]["job_id"]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"seeds": []}, "`seeds` is empty"),
        ({"seeds": [1.5]}, r"`seeds\[0\]` must be an int"),
        ({"initial_states": [[np.nan]]}, r"`initial_states\[0\]` contains NaN"),
        ({"disturbance_models": [3]}, r"`disturbance_models\[0\]` must be a str"),
        ({"axes": {"seed": [1]}}, "reserved"),
        ({"axes": {"method": ["a", "a"]}}, "share the job id"),
        ({"constants": {"obj": object()}}, "not JSON-serialisable"),
    ],
)
def test_expand_grid_rejects_bad_input(kwargs, match):
    """Bad grids raise InvalidInputError naming the argument."""
    base = {"seeds": [0], "initial_states": [[0.0]], "disturbance_models": ["uniform"]}
    base.update(kwargs)
    with pytest.raises(InvalidInputError, match=match):
        expand_grid(**base)


def test_make_job_id_and_spec_validation():
    """make_job_id is order-stable; CampaignSpec rejects missing and repeated ids."""
    assert make_job_id({"b": 2, "a": 1.5, "v": [1]}) == "a=1.5,b=2"
    assert make_job_id({"b": 2, "a": 1}, keys=["b", "a"]) == "b=2,a=1"
    with pytest.raises(InvalidInputError, match="must be a scalar"):
        make_job_id({"v": [1]}, keys=["v"])
    with pytest.raises(InvalidInputError, match="needs a non-empty str 'job_id'"):
        CampaignSpec(jobs=({"seed": 1},))
    with pytest.raises(InvalidInputError, match="repeats the job id 'a'"):
        CampaignSpec(jobs=({"job_id": "a"}, {"job_id": "a"}))


def test_to_jsonable_and_job_rng():
    """numpy values convert to JSON types; job_rng is seeded by the job."""
    out = to_jsonable({"a": np.float64(1.5), "b": np.arange(3), "c": (np.int64(2),)})
    assert out == {"a": 1.5, "b": [0, 1, 2], "c": [2]}
    assert type(out["a"]) is float and type(out["c"][0]) is int
    assert job_rng({"seed": 7}).uniform() == np.random.default_rng(7).uniform()
    with pytest.raises(InvalidInputError, match="job\\['seed'\\]"):
        job_rng({"seed": "x"})
