"""Where the blocks of a sweep run: in this process, in local processes, or on a Dask cluster.

Every executor has the same small interface, used by :func:`dualarc.scale.sweep.run_sweep`:

``imap_unordered(fn, tasks)``
    Call ``fn(task)`` for every task and yield the results *as they complete* (any order).  At
    most ``window`` tasks are in flight at once, so a sweep of any size holds only a bounded
    number of results in memory.  The first task that raises stops the submission of new
    tasks, cancels those not yet started and re-raises in the caller; results already yielded
    have been stored by then, so the sweep resumes from there.
``workers``
    How many tasks run at once (for progress messages and block sizing).
``same_cache``
    Whether the workers load numba's kernels from this machine's cache (true but for a Dask
    cluster reached by address or through a client handed in): the sweep then compiles the
    kernels it needs in this process first, with a progress line per kernel.
``close()`` / context manager
    Release the pool or the Dask client (and the ``LocalCluster`` it started, if any).

:class:`SerialExecutor`
    Runs tasks one after the other in this process (debugging, tiny sweeps, the reference for
    the other executors).
:class:`LocalExecutor` (the default)
    ``concurrent.futures.ProcessPoolExecutor``: one worker process per core.  Each process
    loads the numba kernels once, from the on-disk cache, which the sweep fills first when
    it is cold (:mod:`dualarc.scale.warm`).
:class:`DaskExecutor`
    A Dask ``distributed`` cluster, through Dask's own ``Client.submit`` and ``as_completed``.
    Given a scheduler address (``tcp://HOST:PORT``) it connects to a running cluster, whose
    workers must have the same ``dualarc`` installed; without one it starts a
    ``LocalCluster`` on this machine.  Needs the ``dask`` extra (``dask[distributed]``).

Results do not depend on the executor: every run draws from its own seed
(:func:`dualarc.scale.sweep.run_seed`), so serial, process-pool and Dask sweeps write
identical tables.
"""

from __future__ import annotations

import os
import re
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any

__all__ = [
    "DaskExecutor",
    "Executor",
    "LocalExecutor",
    "SerialExecutor",
    "check_scheduler_address",
    "make_executor",
    "single_threaded_blas",
    "watch_parent",
]

_ADDRESS = re.compile(
    r"^(?P<scheme>tcp|tls|ucx|ws|wss)://(?P<host>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.\-]+)"
    r":(?P<port>[0-9]{1,5})$"
)


def check_scheduler_address(address: Any) -> str:
    """Check a Dask scheduler address has the form ``PROTOCOL://HOST:PORT`` and return it.

    ``PROTOCOL`` is one of Dask's network protocols (``tcp``, ``tls``, ``ucx``, ``ws``,
    ``wss``), ``HOST`` a name, an IPv4 address or a bracketed IPv6 address, ``PORT`` 1-65535.
    Raises ``ValueError`` naming what was given.
    """
    if not isinstance(address, str):
        raise ValueError(
            "scheduler address must be a string PROTOCOL://HOST:PORT (e.g. tcp://10.0.0.5:8786)"
            f"; got {address!r}"
        )
    m = _ADDRESS.match(address.strip())
    if m is None or not 1 <= int(m.group("port")) <= 65535:
        raise ValueError(
            "scheduler address must look like PROTOCOL://HOST:PORT with PROTOCOL one of tcp, "
            f"tls, ucx, ws, wss and PORT in 1-65535 (e.g. tcp://10.0.0.5:8786); got {address!r}"
        )
    return address.strip()


_THREAD_ENV = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS",
               "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS")
_OPENBLAS_SETTERS = ("openblas_set_num_threads", "openblas_set_num_threads64_",
                     "scipy_openblas_set_num_threads", "scipy_openblas_set_num_threads64_")


def _openblas_set_threads(n: int) -> int:
    """Set the thread count of every OpenBLAS already loaded in this process (Linux); returns
    how many libraries were set.  What ``threadpoolctl`` does, for when it is not installed."""
    import ctypes

    try:
        with open("/proc/self/maps") as fh:
            fields = (line.split() for line in fh)
            paths = {f[-1] for f in fields
                     if len(f) >= 6 and "openblas" in f[-1].lower() and ".so" in f[-1]}
    except OSError:
        return 0
    count = 0
    for path in sorted(paths):
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for name in _OPENBLAS_SETTERS:
            fn = getattr(lib, name, None)
            if fn is not None:
                fn(int(n))
                count += 1
                break
    return count


def single_threaded_blas() -> None:
    """Worker-process initialiser: one BLAS / OpenMP thread per process.

    ``N`` worker processes each running an ``N``-thread BLAS oversubscribe ``N`` cores (the
    small stacked ``inv``/``det`` calls of the MEKF measurement model then run about 3x slower
    on 2 cores).  Sets the usual environment variables (for libraries loaded later) and limits
    the already loaded ones: with ``threadpoolctl`` when installed, else OpenBLAS directly.
    """
    for key in _THREAD_ENV:
        os.environ[key] = "1"
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        _openblas_set_threads(1)
    else:
        threadpool_limits(limits=1)


#: How often a pool worker checks that the sweep's process is alive (s).
PARENT_POLL_S = 0.25


def _parent_alive(parent: int) -> bool:
    """Whether the process ``parent`` still runs: it exists and is not a zombie (a process
    killed but not yet reaped by its own parent, a script's ``Popen`` that never waits, still
    answers ``os.kill(pid, 0)``: on Linux its state in ``/proc/<pid>/stat`` says ``Z``)."""
    stat = f"/proc/{parent}/stat"
    if os.path.exists("/proc/self/stat"):
        try:
            with open(stat, encoding="ascii", errors="replace") as fh:
                text = fh.read()
        except (FileNotFoundError, ProcessLookupError):
            return False
        except OSError:
            return True
        state = text[text.rindex(")") + 2 :][:1]
        return state not in ("Z", "X")
    if os.getppid() == parent:
        return True
    if sys.platform == "win32":  # os.kill would terminate it; getppid is all there is
        return False
    try:
        os.kill(parent, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists (another user's process: the pid was reused)
        return False
    return True


def watch_parent(parent: int, interval: float = PARENT_POLL_S) -> threading.Thread:
    """Start a daemon thread that ends this process (``os._exit``) as soon as the process
    ``parent`` is gone: a pool worker must not outlive the sweep that started it (a ``kill
    -9`` of the sweep leaves ``ProcessPoolExecutor`` workers blocked on their task queue
    forever).  Polls every ``interval`` s; works with every start method (fork, spawn,
    forkserver: the pid is checked, not only the parent of this process).  A worker inside a
    compiled kernel that holds the GIL exits when the kernel returns."""

    def run() -> None:
        while True:
            time.sleep(interval)
            if not _parent_alive(parent):
                os._exit(1)

    t = threading.Thread(target=run, name="dualarc-parent-watchdog", daemon=True)
    t.start()
    return t


def _worker_init(parent: int, single_threaded: bool) -> None:
    """Initialiser of the local pool's workers: Ctrl-C is the parent's to handle (a worker
    interrupted at a random point, in the middle of sending a result, can leave the pool
    waiting for the rest of it); die with the parent; one BLAS thread."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    watch_parent(parent)
    if single_threaded:
        single_threaded_blas()


def _positive_int(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ValueError(f"argument '{name}' must be a positive integer; got {value!r}")
    return value


class Executor:
    """Base class: the interface described in the module docstring."""

    workers: int = 1
    #: whether the workers run on this machine and load numba's cache from where this
    #: process does (the sweep then compiles the kernels here first, a line per kernel)
    same_cache: bool = True

    def imap_unordered(self, fn: Callable[[Any], Any], tasks: Iterable[Any]) -> Iterator[Any]:
        raise NotImplementedError

    def start(self) -> None:
        """Start the workers now, if the executor has any of its own (else nothing): a caller
        about to compile in this process starts them first, so that no worker is forked in
        the middle of a compile."""

    def close(self) -> None:
        """Release resources (idempotent)."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def describe(self) -> str:
        return type(self).__name__


class SerialExecutor(Executor):
    """Run every task in this process, in order."""

    workers = 1

    def imap_unordered(self, fn: Callable[[Any], Any], tasks: Iterable[Any]) -> Iterator[Any]:
        for task in tasks:
            yield fn(task)

    def describe(self) -> str:
        return "serial (this process)"


class LocalExecutor(Executor):
    """Local worker processes (``concurrent.futures.ProcessPoolExecutor``).

    Parameters
    ----------
    workers:
        Number of processes (default ``os.cpu_count()``).
    window:
        Tasks in flight at once (default ``2 * workers``): bounds the memory held by results
        waiting to be stored.
    mp_context:
        A ``multiprocessing`` context (default: the platform's, ``fork`` on Linux).
    single_threaded:
        Run each worker with one BLAS thread (default ``True``: the processes are the
        parallelism; see :func:`single_threaded_blas`).

    Every worker watches this process (:func:`watch_parent`) and exits within about
    :data:`PARENT_POLL_S` s when it is killed, even by ``kill -9``.
    """

    def __init__(self, workers: int | None = None, *, window: int | None = None,
                 mp_context: Any = None, single_threaded: bool = True) -> None:
        self.workers = _positive_int("workers", workers if workers is not None
                                     else (os.cpu_count() or 1))
        self.window = _positive_int("window", window if window is not None else 2 * self.workers)
        self._mp_context = mp_context
        self._single_threaded = bool(single_threaded)
        self._pool: ProcessPoolExecutor | None = None

    def _get_pool(self) -> ProcessPoolExecutor:
        if self._pool is None:
            self._pool = ProcessPoolExecutor(max_workers=self.workers,
                                             mp_context=self._mp_context,
                                             initializer=_worker_init,
                                             initargs=(os.getpid(), self._single_threaded))
        return self._pool

    def start(self) -> None:
        """Launch the worker processes now (forked from this thread, on Linux, at the pool's
        first task: here a no-op one)."""
        self._get_pool().submit(int).result()

    def imap_unordered(self, fn: Callable[[Any], Any], tasks: Iterable[Any]) -> Iterator[Any]:
        pool = self._get_pool()
        it = iter(tasks)
        pending: set[Future] = set()
        try:
            for task in it:
                pending.add(pool.submit(fn, task))
                if len(pending) >= self.window:
                    break
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    result = fut.result()  # re-raises the task's exception
                    for task in it:
                        pending.add(pool.submit(fn, task))
                        break
                    yield result
        finally:
            for fut in pending:
                fut.cancel()

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def describe(self) -> str:
        return f"{self.workers} local process(es)"


class DaskExecutor(Executor):
    """A Dask ``distributed`` cluster (``Client.submit`` and ``distributed.as_completed``).

    Parameters
    ----------
    address:
        Scheduler address ``tcp://HOST:PORT`` of a running cluster (its workers need the same
        ``dualarc`` installed), or ``None`` to start a ``LocalCluster`` here.
    client:
        An existing ``distributed.Client`` to use instead (not closed by :meth:`close`).
    n_workers, threads_per_worker, processes:
        ``LocalCluster`` settings when ``address`` is ``None`` (defaults: one single-threaded
        worker process per core).  ``processes=False`` runs the workers as threads of this
        process (quick to start; used by the tests).
    window:
        Tasks in flight at once (default ``2 *`` the cluster's thread count, at least 2).
    timeout:
        Seconds to wait for the scheduler when connecting (default 10).
    """

    def __init__(self, address: str | None = None, *, client: Any = None,
                 n_workers: int | None = None, threads_per_worker: int = 1,
                 processes: bool = True, window: int | None = None, timeout: float = 10.0,
                 **cluster_kwargs: Any) -> None:
        if address is not None:
            address = check_scheduler_address(address)
        try:
            from distributed import Client, LocalCluster
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise ImportError(
                "the Dask executor needs dask.distributed: pip install 'dask[distributed]' "
                "(or the dualarc extra 'dask')"
            ) from exc
        self.address = address
        self._own_client = client is None
        # a LocalCluster started here shares this machine's cache; a cluster reached by
        # address, or a client handed in, has workers of its own
        self.same_cache = address is None and client is None
        self._cluster = None
        if client is not None:
            self.client = client
        elif address is not None:
            self.client = Client(address, timeout=timeout)
        else:
            n = n_workers if n_workers is not None else (os.cpu_count() or 1)
            self._cluster = LocalCluster(n_workers=_positive_int("n_workers", n),
                                         threads_per_worker=threads_per_worker,
                                         processes=processes, dashboard_address=None,
                                         **cluster_kwargs)
            self.client = Client(self._cluster)
        threads = sum(self.client.nthreads().values()) or 1
        self.workers = threads
        self.window = _positive_int("window", window if window is not None
                                    else max(2, 2 * threads))

    def imap_unordered(self, fn: Callable[[Any], Any], tasks: Iterable[Any]) -> Iterator[Any]:
        from distributed import as_completed

        it = iter(tasks)
        first = []
        for task in it:
            first.append(self.client.submit(fn, task, pure=False))
            if len(first) >= self.window:
                break
        if not first:
            return
        ac = as_completed(first, with_results=True)
        try:
            for _fut, result in ac:
                for task in it:
                    ac.add(self.client.submit(fn, task, pure=False))
                    break
                yield result
        finally:
            left = list(ac.futures) if hasattr(ac, "futures") else []
            if left:
                self.client.cancel(left)

    def close(self) -> None:
        if getattr(self, "client", None) is not None and self._own_client:
            self.client.close()
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None
        self.client = None

    def describe(self) -> str:
        where = self.address or "a LocalCluster on this machine"
        return f"Dask cluster at {where} ({self.workers} thread(s))"


def make_executor(workers: int | None = None, scheduler: str | None = None) -> Executor:
    """The executor the CLI asks for: Dask at ``scheduler`` when given, else local processes
    (``workers`` of them; ``workers=1`` runs serially in this process)."""
    if scheduler is not None:
        return DaskExecutor(check_scheduler_address(scheduler))
    if workers is not None and _positive_int("workers", workers) == 1:
        return SerialExecutor()
    return LocalExecutor(workers)
