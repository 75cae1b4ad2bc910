"""The execution seam: task order, stores and resume, seeds, executors, mu_sweep on an executor."""

import time
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pytest

from mulft.blocks import BlockStructure, ComplexFull, ComplexScalar
from mulft.execution import Progress, TaskStore, executor_from, monte_carlo, run_tasks, task_seed
from mulft.sweep import mu_sweep


def slow_square(x):
    time.sleep(0.02 * (3 - x % 4))  # later tasks finish first
    return x * x


def uniform_pair(rng):
    return float(rng.uniform()), int(rng.integers(1000))


def test_results_come_back_in_task_order_whatever_completes_first():
    want = [x * x for x in range(8)]
    with ThreadPoolExecutor(4) as ex:
        seen = []
        got = run_tasks(slow_square, range(8), executor=ex, progress=lambda d, n, k: seen.append(k))
    assert got == want
    assert sorted(seen) == list(range(8)) and seen != list(range(8))  # gathered as completed
    assert run_tasks(slow_square, range(8)) == want


def test_process_pool_and_star():
    with executor_from(workers=2, backend="processes") as ex:
        assert isinstance(ex, ProcessPoolExecutor)
        assert run_tasks(pow, [(2, 10), (3, 3)], executor=ex, star=True) == [1024, 27]


class Boom(RuntimeError):
    pass


def test_interrupted_run_resumes_from_the_store(tmp_path):
    store = TaskStore(tmp_path / "out.tasks", namespace="ns1")
    calls = []

    def f(x):
        calls.append(x)
        if x == 3 and len(calls) == 4:
            raise Boom("interrupted")
        return {"x": x, "y": np.sqrt(x)}

    keys = [["point", x] for x in range(6)]
    with pytest.raises(Boom):
        run_tasks(f, range(6), keys=keys, store=store)
    assert len(store) == 3 and ["point", 2] in store and ["point", 3] not in store
    calls.clear()
    got = run_tasks(f, range(6), keys=keys, store=store)
    assert calls == [3, 4, 5]  # the finished tasks were not run again
    assert got == [{"x": x, "y": np.sqrt(x)} for x in range(6)]
    other = TaskStore(store.folder, namespace="ns2")  # another study never sees these results
    assert ["point", 0] not in other
    store.clear()
    assert len(store) == 0 and not store.folder.exists()


def test_monte_carlo_does_not_depend_on_batches_or_backend():
    a = monte_carlo(uniform_pair, 10, seed=7, batch=3)
    with ThreadPoolExecutor(2) as ex:
        b = monte_carlo(uniform_pair, 10, seed=7, batch=4, executor=ex)
    assert a == b and len(set(a)) == 10
    assert monte_carlo(uniform_pair, 10, seed=8)[0] != a[0]
    assert task_seed("mach", 0.6) == task_seed("mach", 0.6) != task_seed("mach", 0.6, base=1)


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="workers"):
        with executor_from(workers=0):
            pass
    with pytest.raises(ValueError, match="tcp://"):
        with executor_from(scheduler="localhost"):
            pass
    with pytest.raises(TypeError, match="submit"):
        run_tasks(abs, [1], executor=object())
    with pytest.raises(ValueError, match="keys"):
        run_tasks(abs, [1, 2], keys=[1])
    with pytest.raises(ValueError, match="progress"):
        Progress(3, mode="loud")
    with executor_from(workers=1) as ex:
        assert ex is None


def test_progress_log_lines(caplog):
    caplog.set_level("INFO", logger="mulft.execution")
    run_tasks(abs, [-1, -2], progress="log", desc="demo tasks")
    assert "demo tasks: 2/2 done" in caplog.text


def test_mu_sweep_on_a_process_pool_equals_the_serial_chunked_run():
    rng = np.random.default_rng(0)
    n = 4
    a = -np.diag([0.5, 1.0, 2.0, 3.0]) + 0.3 * rng.standard_normal((n, n))
    b, c = rng.standard_normal((n, 3)), rng.standard_normal((3, n))
    st = BlockStructure([ComplexScalar("s", 2), ComplexFull("f", 1, 1)])
    plant = (a, b, c, np.zeros((3, 3)), st)
    w = np.linspace(0.0, 5.0, 8)
    opts = dict(refine=False, progress=False, lmi=False)
    ref = mu_sweep(plant, w, n_chunks=3, **opts)
    with ProcessPoolExecutor(2) as ex:
        par = mu_sweep(plant, w, executor=ex, n_chunks=3, **opts)
    assert np.array_equal(ref.upper, par.upper) and np.array_equal(ref.lower, par.lower)
    ds = pytest.importorskip("xarray") and par.to_dataset()
    assert np.array_equal(ds["mu_upper"].values, ref.upper) and ds["frequency"].attrs["units"] == "rad/s"
    one = mu_sweep(plant, w, **opts)  # one warm-started chain
    assert np.allclose(one.upper, ref.upper, rtol=1e-2)
