"""The process pool: one BLAS/OpenMP thread per worker, the parent's environment restored."""
import os

from dyngrasp.infra import parallel


def _threads(_):
    return {k: os.environ.get(k) for k in parallel.WORKER_THREAD_VARS}


def test_workers_get_one_thread_and_the_parent_keeps_its_setting(monkeypatch):
    monkeypatch.setenv("OMP_NUM_THREADS", "7")
    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    got = parallel.pmap(_threads, range(2), n_workers=2, progress=False)
    assert got == [{k: "1" for k in parallel.WORKER_THREAD_VARS}] * 2
    assert os.environ["OMP_NUM_THREADS"] == "7" and "OPENBLAS_NUM_THREADS" not in os.environ


def test_single_threaded_children_restores_on_error(monkeypatch):
    monkeypatch.setenv("MKL_NUM_THREADS", "3")
    try:
        with parallel.single_threaded_children():
            assert os.environ["MKL_NUM_THREADS"] == "1"
            raise RuntimeError("boom")
    except RuntimeError:
        pass
    assert os.environ["MKL_NUM_THREADS"] == "3"
