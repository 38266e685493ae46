"""Fixtures shared by the campaign tests."""

import logging

import pytest


@pytest.fixture(scope="session")
def dask_cluster():
    """A two-process Dask LocalCluster (one thread each) with its logging silenced."""
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None,
        silence_logs=logging.ERROR, worker_dashboard_address=None,
    )
    yield cluster
    cluster.close()


@pytest.fixture(scope="session")
def dask_client(dask_cluster):
    """A client of :func:`dask_cluster`."""
    distributed = pytest.importorskip("distributed")
    client = distributed.Client(dask_cluster)
    yield client
    client.close()
