"""Tests of record reading and aggregation."""

import json

import pytest

from selftrig.campaign import aggregate_records, read_records
from selftrig.errors import InvalidInputError


def _rec(job_id, method, failed=False, **result):
    return {"job_id": job_id, "params": {"method": method, "seed": int(job_id)},
            "failed": failed, "cause": "ValueError: x" if failed else None,
            "result": {} if failed else result}


def test_aggregate_default_means_and_failures():
    """Default metrics: count, failures, means over successful records only."""
    recs = [_rec("1", "b", value=1.0, hit=True), _rec("2", "a", value=3.0, hit=False),
            _rec("3", "a", value=5.0, hit=True), _rec("4", "a", failed=True)]
    rows = aggregate_records(recs, group_by="method")
    assert [r["method"] for r in rows] == ["a", "b"]
    a = rows[0]
    assert (a["count"], a["failures"]) == (3, 1)
    assert a["mean_value"] == pytest.approx(4.0, rel=0, abs=1e-15)
    assert a["mean_hit"] == pytest.approx(0.5, rel=0, abs=1e-15)


def test_aggregate_order_independent_and_multi_key():
    """Rows do not depend on record order; several keys and None groups work."""
    recs = [_rec(str(i), "ab"[i % 2], value=0.1 * i) for i in range(10)]
    recs.append({"job_id": "x", "params": {}, "failed": False, "result": {"value": 1.0}})
    fwd = aggregate_records(recs, group_by=("method",))
    rev = aggregate_records(list(reversed(recs)), group_by=("method",))
    assert fwd == rev
    assert [r["method"] for r in fwd] == [None, "a", "b"]
    assert aggregate_records(recs, group_by=None)[0]["count"] == 11


def test_aggregate_custom_metrics_fn():
    """A caller's metrics function receives every record of the group."""
    recs = [_rec("1", "a", value=1.0), _rec("2", "a", failed=True)]

    def metrics(group):
        return {"n_seen": len(group), "max_value": max(r["result"].get("value", 0) for r in group)}

    rows = aggregate_records(recs, metrics_fn=metrics)
    assert rows == [{"method": "a", "count": 2, "failures": 1, "n_seen": 2, "max_value": 1.0}]
    with pytest.raises(InvalidInputError, match="'count'"):
        aggregate_records(recs, metrics_fn=lambda g: {"count": 0})
    with pytest.raises(InvalidInputError, match="must return a mapping"):
        aggregate_records(recs, metrics_fn=lambda g: [1])


def test_read_records_truncated_last_line_and_corruption(tmp_path):
    """A truncated last line is skipped; a bad line in the middle raises."""
    good = [json.dumps(_rec(str(i), "a", value=i)) for i in range(3)]
    path = tmp_path / "r.jsonl"
    path.write_text("\n".join(good) + "\n" + good[0][:17])
    assert [r["job_id"] for r in read_records(path)] == ["0", "1", "2"]
    path.write_text(good[0] + "\n{broken\n" + good[1] + "\n")
    with pytest.raises(InvalidInputError, match="line 2 is not valid JSON"):
        read_records(path)
    path.write_text('{"no_id": 1}\n' + good[1] + "\n")
    with pytest.raises(InvalidInputError, match="line 1 is not a campaign record"):
        read_records(path)
