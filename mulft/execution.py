"""One execution seam for long computations: serial, a process pool or dask.distributed.

:func:`run_tasks` applies a function to a list of independent tasks. Without an executor the tasks
run in order in this process; with one (any object with ``submit``: a
:class:`concurrent.futures.ProcessPoolExecutor`, ``distributed.Client.get_executor()``, a
``distributed.Client`` itself, ``mpi4py.futures.MPIPoolExecutor``) they are submitted together and
gathered with :func:`concurrent.futures.as_completed`, so that progress, logging and the task store
see each result as it lands. The results always come back in task order, and a task never sees
which worker runs it or in which order: a computation whose tasks are deterministic gives the same
numbers, bit for bit, on every backend (seed random numbers from the task's coordinates with
:func:`task_seed`, never from a global generator).

:class:`TaskStore` keeps finished results on disk (one file per task, written atomically as each
task completes) so that an interrupted run can be resumed: tasks already in the store are not run
again. :func:`executor_from` builds a backend from a worker count or a scheduler address and closes
it afterwards. :func:`monte_carlo` samples a function at independently seeded random points on the
same seam.

Examples
--------
>>> run_tasks(pow, [(2, 3), (3, 2)], star=True)
[8, 9]
>>> with executor_from(workers=None) as ex:   # serial
...     run_tasks(abs, [-1, 2, -3], executor=ex)
[1, 2, 3]
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import logging
import os
import pickle
import shutil
import sys
import time
from concurrent.futures import as_completed
from pathlib import Path

import numpy as np

__all__ = ["run_tasks", "task_seed", "content_hash", "TaskStore", "executor_from", "monte_carlo",
           "Progress"]

log = logging.getLogger("mulft.execution")


def content_hash(obj) -> str:
    """A stable hex digest (SHA-256) of a JSON-like object (keys sorted; other objects by ``repr``).

    Parameters
    ----------
    obj : object
        Dicts, lists, strings, numbers; anything else is hashed through ``repr``.

    Returns
    -------
    str
        64 hexadecimal characters, the same in every process and session.

    Examples
    --------
    >>> content_hash({"a": 1, "b": [2, 3]}) == content_hash({"b": [2, 3], "a": 1})
    True
    """
    text = json.dumps(obj, sort_keys=True, default=repr, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def task_seed(*coordinates, base: int = 0) -> int:
    """A random seed derived from a task's coordinates (not from its position in a chunk or worker).

    Parameters
    ----------
    *coordinates
        What identifies the task (e.g. ``"fuel", 1000.0, 0.6``); JSON-like values.
    base : int
        The user's master seed.

    Returns
    -------
    int
        A 63-bit seed for :func:`numpy.random.default_rng`.

    Examples
    --------
    >>> task_seed("mach", 0.6, base=1) == task_seed("mach", 0.6, base=1) != task_seed("mach", 0.7, base=1)
    True
    """
    return int(content_hash([int(base), list(coordinates)])[:16], 16) >> 1


class TaskStore:
    """Finished task results on disk, one pickle file per task, keyed by a namespace and the task key.

    A result is written to a temporary file and renamed into place, so a file in the store is always
    complete. Only load stores you wrote yourself (pickle runs code on load).

    Parameters
    ----------
    folder : str or Path
        Folder of the store (created when the first result is written).
    namespace : str
        What the results depend on besides the task key (e.g. :func:`content_hash` of the study
        specification and the program version): results of another namespace are never returned.

    Examples
    --------
    >>> import tempfile
    >>> st = TaskStore(tempfile.mkdtemp(), "demo")
    >>> st.put(("fuel", 1000.0), {"mach": 0.71}); ("fuel", 1000.0) in st, st.get(("fuel", 1000.0))
    (True, {'mach': 0.71})
    >>> st.clear(); len(st)
    0
    """

    def __init__(self, folder, namespace: str = ""):
        self.folder = Path(folder)
        self.namespace = str(namespace)

    def path(self, key) -> Path:
        """File of the task ``key`` (JSON-like).

        Parameters
        ----------
        key : object
            The task key.
        """
        return self.folder / f"{content_hash([self.namespace, key])[:32]}.pkl"

    def __contains__(self, key) -> bool:
        return self.path(key).is_file()

    def __len__(self) -> int:
        return len(list(self.folder.glob("*.pkl"))) if self.folder.is_dir() else 0

    def get(self, key):
        """The stored result of ``key`` (KeyError when absent).

        Parameters
        ----------
        key : object
            The task key.
        """
        p = self.path(key)
        if not p.is_file():
            raise KeyError(key)
        with open(p, "rb") as fh:
            return pickle.load(fh)

    def put(self, key, value) -> None:
        """Store ``value`` as the result of ``key`` (atomically).

        Parameters
        ----------
        key : object
            The task key.
        value : object
            A picklable result.
        """
        self.folder.mkdir(parents=True, exist_ok=True)
        p = self.path(key)
        tmp = p.with_name(f"{p.stem}.{os.getpid()}.tmp")
        with open(tmp, "wb") as fh:
            pickle.dump(value, fh, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, p)

    def clear(self) -> None:
        """Remove the store's folder and everything in it."""
        shutil.rmtree(self.folder, ignore_errors=True)


class Progress:
    """Progress of a batch of tasks: a tqdm bar, log lines, a callback, or nothing.

    Parameters
    ----------
    total : int
        Number of tasks.
    desc : str
        What the tasks are (bar label, log prefix).
    mode : bool, str or callable, optional
        ``None``/``False``: nothing; ``True`` or ``"auto"``: a bar (:mod:`tqdm.auto`: a terminal
        bar, or a widget in Jupyter) when stderr is a terminal or a notebook runs, else log lines;
        ``"bar"``; ``"log"`` (INFO lines of the ``mulft.execution`` logger, at most one per
        ``every_s`` seconds plus the last); a callable ``f(done, total, key)``.
    every_s : float
        Least seconds between two log lines.
    """

    def __init__(self, total: int, desc: str = "tasks", mode=None, every_s: float = 5.0):
        self.total, self.desc, self.done = int(total), desc, 0
        self.every_s = float(every_s)
        self._bar, self._cb, self._log = None, None, False
        self._t0 = self._last = time.perf_counter()
        if callable(mode):
            self._cb = mode
        elif mode in (True, "auto", "bar"):
            if mode == "bar" or _interactive():
                self._bar = _tqdm(total, desc)
            self._log = self._bar is None
        elif mode == "log":
            self._log = True
        elif mode not in (None, False):
            raise ValueError("progress must be None, a bool, 'auto', 'bar', 'log' or a callable, "
                             f"got {mode!r}")

    def update(self, key=None, skipped: bool = False) -> None:
        """One more task finished (``skipped``: taken from a task store).

        Parameters
        ----------
        key : object, optional
            The task's key (for the callback and the log line).
        skipped : bool
            The result came from a store, not a computation.
        """
        self.done += 1
        if self._bar is not None:
            self._bar.update(1)
        if self._cb is not None:
            self._cb(self.done, self.total, key)
        now = time.perf_counter()
        if self._log and (self.done == self.total or now - self._last >= self.every_s):
            self._last = now
            log.info("%s: %d/%d done%s (%.1f s)", self.desc, self.done, self.total,
                     " (from the task store)" if skipped else "", now - self._t0)

    def close(self) -> None:
        """Close the bar (if any)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def _interactive() -> bool:
    if "ipykernel" in sys.modules:
        return True
    return bool(getattr(sys.stderr, "isatty", lambda: False)())


def _tqdm(total, desc):
    try:
        from tqdm.auto import tqdm
    except ImportError:  # tqdm is optional: fall back to log lines
        return None
    return tqdm(total=total, desc=desc, leave=False)


def _as_executor(executor):
    """A ``distributed.Client`` becomes its ``concurrent.futures`` executor; others are used as given."""
    if executor is not None and hasattr(executor, "get_executor") and hasattr(executor, "scheduler_info"):
        return executor.get_executor()
    if executor is not None and not callable(getattr(executor, "submit", None)):
        raise TypeError(f"executor must have a submit method, got {type(executor).__name__}")
    return executor


def run_tasks(fn, tasks, *, executor=None, keys=None, store=None, progress=None, desc="tasks",
              star=False):
    """``[fn(t) for t in tasks]`` on an executor, gathered as completed, returned in task order.

    Parameters
    ----------
    fn : callable
        The task function (picklable, i.e. defined at module level or a picklable callable object,
        for process pools and dask).
    tasks : sequence
        The tasks' arguments.
    executor : executor, optional
        Anything with ``submit(fn, *args)`` returning :class:`concurrent.futures.Future`
        (process or thread pools, ``Client.get_executor()``, MPI pools) or a ``distributed.Client``.
        None: serial, in this process, in task order.
    keys : sequence, optional
        One JSON-like key per task for the store and the progress (default: the task's index).
    store : TaskStore, optional
        Tasks whose key is in the store are not run (their stored result is returned); every
        finished task is written to it as it completes, so an interrupted run can be resumed.
    progress : bool, str or callable, optional
        See :class:`Progress`.
    desc : str
        What the tasks are (progress label).
    star : bool
        Call ``fn(*t)`` instead of ``fn(t)``.

    Returns
    -------
    list
        The results, in the order of ``tasks``.

    Raises
    ------
    Exception
        The first failing task's exception (the tasks not started yet are cancelled; finished ones
        are in the store).
    """
    tasks = list(tasks)
    keys = list(range(len(tasks))) if keys is None else list(keys)
    if len(keys) != len(tasks):
        raise ValueError(f"{len(keys)} keys for {len(tasks)} tasks")
    out = [None] * len(tasks)
    todo = []
    bar = Progress(len(tasks), desc, progress)
    try:
        for i, k in enumerate(keys):
            if store is not None and k in store:
                out[i] = store.get(k)
                bar.update(k, skipped=True)
            else:
                todo.append(i)
        if todo:
            log.debug("%s: %d task(s) to run, %d from the store", desc, len(todo), len(tasks) - len(todo))
        ex = _as_executor(executor)
        if ex is None:
            for i in todo:
                out[i] = fn(*tasks[i]) if star else fn(tasks[i])
                _finish(store, keys[i], out[i], bar)
        else:
            futs = {(ex.submit(fn, *tasks[i]) if star else ex.submit(fn, tasks[i])): i for i in todo}
            try:
                for fut in as_completed(futs):
                    i = futs[fut]
                    out[i] = fut.result()
                    _finish(store, keys[i], out[i], bar)
            except BaseException:
                for fut in futs:
                    fut.cancel()
                raise
    finally:
        bar.close()
    return out


def _finish(store, key, value, bar):
    if store is not None:
        store.put(key, value)
    bar.update(key)


@contextlib.contextmanager
def executor_from(workers=None, scheduler=None, *, backend="auto", timeout_s: float = 20.0):
    """An executor for ``workers`` local processes or a running dask scheduler, closed on exit.

    Parameters
    ----------
    workers : int, optional
        Number of local worker processes (None or 1: serial, the context yields None).
    scheduler : str, optional
        Address of a running dask scheduler (``tcp://HOST:PORT``); overrides ``workers``.
    backend : {"auto", "dask", "processes"}
        Local workers as a ``distributed.LocalCluster`` (one thread per worker process) or a
        :class:`concurrent.futures.ProcessPoolExecutor`; ``"auto"``: dask when
        ``dask.distributed`` is installed.
    timeout_s : float
        Seconds to wait for the scheduler to answer.

    Yields
    ------
    executor or None
        An object with ``submit`` for :func:`run_tasks`.
    """
    if backend not in ("auto", "dask", "processes"):
        raise ValueError(f"backend must be 'auto', 'dask' or 'processes', got {backend!r}")
    if scheduler is not None:
        if not isinstance(scheduler, str) or "://" not in scheduler:
            raise ValueError(f"scheduler must be an address like tcp://HOST:PORT, got {scheduler!r}")
        Client = _distributed("--scheduler").Client
        try:
            client = Client(scheduler, timeout=timeout_s)
        except (OSError, TimeoutError) as exc:
            raise OSError(f"cannot connect to the dask scheduler at {scheduler}: {exc}") from exc
        try:
            yield client.get_executor()
        finally:
            client.close()
        return
    if workers is not None and (not isinstance(workers, (int, np.integer)) or isinstance(workers, bool)
                                or workers < 1):
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    if workers is None or workers == 1:
        yield None
        return
    use_dask = backend == "dask" or (backend == "auto" and _has_distributed())
    if not use_dask:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(int(workers)) as pool:
            yield pool
        return
    d = _distributed("workers")
    cluster = d.LocalCluster(n_workers=int(workers), threads_per_worker=1, processes=True,
                             dashboard_address=":0")
    client = d.Client(cluster)
    try:
        yield client.get_executor()
    finally:
        client.close()
        cluster.close()


def _has_distributed() -> bool:
    import importlib.util

    return importlib.util.find_spec("distributed") is not None


def _distributed(what):
    try:
        import distributed
    except ImportError as exc:
        raise ImportError(f"{what} needs dask.distributed: pip install 'mulft[distributed]'") from exc
    return distributed


def _mc_batch(fn, seed, indices):
    return [fn(np.random.default_rng(task_seed("sample", int(i), base=seed))) for i in indices]


def monte_carlo(fn, n_samples: int, *, seed: int = 0, executor=None, batch: int = 64, progress=None,
                store=None):
    """``fn(rng)`` for ``n_samples`` independently seeded generators, in batches on an executor.

    Sample ``i`` draws from ``numpy.random.default_rng(task_seed("sample", i, base=seed))``, so the
    samples do not depend on the batch size, the backend or the worker order.

    Parameters
    ----------
    fn : callable
        ``fn(rng) -> value`` (picklable for process pools and dask).
    n_samples : int
        Number of samples.
    seed : int
        Master seed.
    executor : executor, optional
        See :func:`run_tasks` (None: serial).
    batch : int
        Samples per task.
    progress : bool, str or callable, optional
        See :class:`Progress` (counts batches).
    store : TaskStore, optional
        Resume an interrupted run (batches keyed by their first sample and size).

    Returns
    -------
    list
        The ``n_samples`` values in sample order.

    Examples
    --------
    >>> a = monte_carlo(lambda r: r.uniform(), 5, seed=3, batch=2)
    >>> a == monte_carlo(lambda r: r.uniform(), 5, seed=3, batch=5)
    True
    """
    n = int(n_samples)
    if n < 0 or int(batch) < 1:
        raise ValueError(f"n_samples must be >= 0 and batch >= 1, got {n_samples!r}, {batch!r}")
    starts = range(0, n, int(batch))
    tasks = [(fn, int(seed), range(s, min(s + int(batch), n))) for s in starts]
    keys = [["monte_carlo", int(seed), s, int(batch)] for s in starts]
    parts = run_tasks(_mc_batch, tasks, executor=executor, keys=keys, store=store,
                      progress=progress, desc="samples", star=True)
    return [v for p in parts for v in p]
