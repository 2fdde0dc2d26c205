"""Running work on a Dask cluster (``distributed``, the optional ``distributed`` extra), and the
content tokens and per-process caches that let a worker keep what it was sent.

Dask is imported only when a ``client=`` is given. Nothing here knows sdaas_fast's types: the
callers (:meth:`sdaas_fast.routing.Planner.route_many`, :func:`sdaas_fast.sweep`) hand in a
shared object (scattered once to every worker, ``broadcast=True``), the items (chunks of work)
and a function ``fn(shared, item)``; :func:`map_ordered` returns ``fn``'s results in item order.

Faults: a worker that dies with a chunk in flight loses nothing. The scheduler gives the chunk to
another worker (and counts the death: after ``distributed.scheduler.allowed-failures`` deaths,
default 3, the chunk fails with ``KilledWorker``); the shared object is on every worker, so the
survivors and the nanny's fresh worker fetch it from a peer. ``retries`` re-runs a chunk whose
function raised (a lost connection, say). Imports nothing from the package except the errors.
"""

from __future__ import annotations

import hashlib
import math
import os
import threading
import uuid
from collections import OrderedDict
from collections.abc import Callable, Hashable, Sequence
from typing import Any, TypeVar

import numpy as np

from .errors import InputError

__all__ = ["DEFAULT_CHUNKS_PER_WORKER", "DEFAULT_RETRIES", "TokenCache", "aligned", "auto_chunk_size", "check_client",
           "check_chunk_size", "chunks", "content_token", "host_threads", "map_ordered", "require_distributed",
           "task_threads"]

T = TypeVar("T")
R = TypeVar("R")

DEFAULT_RETRIES = 2
"""Times a chunk whose function raised is re-run on the cluster (a worker's death is not counted
here: the scheduler reschedules such chunks by itself)."""
DEFAULT_CHUNKS_PER_WORKER = 4
"""The automatic chunk size cuts the work into about this many chunks per worker thread: enough
for the scheduler to balance uneven chunks and to lose little when a worker dies, few enough that
the per-chunk cost (a few milliseconds of scheduling and transfer) stays small."""

_HINT = "pip install 'sdaas-fast[distributed]'"


def require_distributed() -> Any:
    """The ``distributed`` module, or an ImportError with the install hint."""
    try:
        import distributed
    except ImportError:
        raise ImportError(f"client=: running on a Dask cluster needs the 'distributed' package: {_HINT}") from None
    return distributed


def check_client(client: Any) -> Any:
    """``client`` when it is a ``distributed.Client`` (TypeError otherwise)."""
    distributed = require_distributed()
    if not isinstance(client, distributed.Client):
        raise TypeError(f"client: expected a distributed.Client, got {type(client).__name__}")
    return client


def check_chunk_size(chunk_size: Any) -> int | None:
    if chunk_size is None:
        return None
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, (int, np.integer)) or chunk_size < 1:
        raise InputError(f"chunk_size: expected an integer >= 1 or None, got {chunk_size!r}", arg="chunk_size")
    return int(chunk_size)


def _worker_threads(client: Any) -> int:
    info = client.scheduler_info()
    return max(1, sum(int(w.get("nthreads", 1)) for w in info.get("workers", {}).values()))


def auto_chunk_size(n_items: int, client: Any, *, per_worker: int = DEFAULT_CHUNKS_PER_WORKER,
                    max_size: int | None = None) -> int:
    """About ``per_worker`` chunks per worker thread of the cluster (at least 1 item each)."""
    size = max(1, math.ceil(n_items / (per_worker * _worker_threads(client))))
    return size if max_size is None else min(size, max_size)


def chunks(n: int, size: int) -> list[slice]:
    """``[0, n)`` cut into consecutive slices of ``size`` (the last one shorter)."""
    return [slice(k, min(k + size, n)) for k in range(0, n, size)]


def host_threads(client: Any) -> dict[str, int]:
    """Dask threads per host of the cluster, so a task can size its own thread pool to the
    cores it shares: ``task_threads`` = cores of the host // Dask threads on the host."""
    out: dict[str, int] = {}
    for addr, w in client.scheduler_info().get("workers", {}).items():
        host = str(w.get("host") or addr.rsplit(":", 1)[0])
        out[host] = out.get(host, 0) + int(w.get("nthreads", 1))
    return out


def task_threads(threads_by_host: dict[str, int]) -> int:
    """Inside a Dask task: the threads its Rust call may use, the host's cores shared among the
    Dask threads on that host (at least 1), so 2 one-thread workers on 2 cores use 1 each."""
    cores = os.cpu_count() or 1
    try:
        from distributed import get_worker

        w = get_worker()
        host = str(w.address).split("://", 1)[-1].rsplit(":", 1)[0]
        n = threads_by_host.get(host) or int(w.state.nthreads)
    except (ImportError, ValueError, AttributeError):  # pragma: no cover - not inside a worker
        n = 1
    return max(1, cores // max(1, n))


def map_ordered(client: Any, fn: Callable[[Any, T], R], shared: Any, items: Sequence[T], *,
                retries: int = DEFAULT_RETRIES, label: str = "sdaas",
                progress: Callable[[int], None] | None = None) -> list[R]:
    """``[fn(shared, item) for item in items]`` on the cluster, in item order.

    ``shared`` is scattered once to every worker (``broadcast=True``), and each item is one
    task that receives it (the worker deserializes it once per call; types that are expensive to
    build keep a per-process cache keyed by content token, see :class:`TokenCache`). ``progress(k)`` is called with the index of each item as it finishes."""
    distributed = require_distributed()
    if isinstance(retries, bool) or not isinstance(retries, (int, np.integer)) or retries < 0:
        raise InputError(f"retries: expected an integer >= 0, got {retries!r}", arg="retries")
    if not items:
        return []
    # a fresh key per call: re-scattering a key the previous call is releasing races with its deletion
    [fut] = client.scatter([shared], broadcast=True, hash=False)
    run = uuid.uuid4().hex[:12]
    futures = [client.submit(fn, fut, item, key=f"{label}-{run}-{k}", pure=False, retries=int(retries))
               for k, item in enumerate(items)]
    where = {f.key: k for k, f in enumerate(futures)}
    out: list[Any] = [None] * len(futures)
    try:
        for f in distributed.as_completed(futures):
            k = where[f.key]
            out[k] = f.result()
            if progress is not None:
                progress(k)
    finally:
        client.cancel(futures)
        del fut
    return out


def aligned(a: Any) -> Any:
    """``a`` itself when it is an aligned, C-contiguous numpy array, else an aligned C copy (other
    values unchanged). Dask's out-of-band pickling can hand a worker arrays on unaligned buffers,
    which the compiled core refuses to read in place."""
    if isinstance(a, np.ndarray) and not (a.flags.aligned and a.flags.c_contiguous):
        out = np.array(a, order="C")
        if not a.flags.writeable:
            out.setflags(write=False)
        return out
    return a


def content_token(*parts: Any) -> str:
    """A hex digest of values: numpy arrays (dtype, shape and bytes; object arrays by their
    ``repr``), numbers, strings, None, and tuples, lists and dicts of them. Equal content gives
    equal tokens in every process."""
    h = hashlib.blake2b(digest_size=20)

    def feed(x: Any) -> None:
        if isinstance(x, np.ndarray):
            h.update(f"nd{x.dtype.str}{x.shape}".encode())
            if x.dtype.kind == "O":
                h.update(repr(x.tolist()).encode())
            else:
                h.update(np.ascontiguousarray(x).tobytes())
        elif isinstance(x, (tuple, list)):
            h.update(f"seq{len(x)}(".encode())
            for y in x:
                feed(y)
            h.update(b")")
        elif isinstance(x, dict):
            h.update(f"map{len(x)}(".encode())
            for k in sorted(x, key=repr):
                feed(k)
                feed(x[k])
            h.update(b")")
        elif x is None or isinstance(x, (bool, int, float, str, np.generic)):
            h.update(f"{type(x).__name__}:{x!r};".encode())
        else:
            raise TypeError(f"content_token: cannot hash a {type(x).__name__}")

    feed(parts)
    return h.hexdigest()


class TokenCache:
    """A process-wide, thread-safe LRU of built objects keyed by content token, with counters.

    On a Dask worker this keeps what was expensive to build (a routing planner and its station
    graph) across the chunks and the calls that send the same content."""

    def __init__(self, maxsize: int) -> None:
        self.maxsize = maxsize
        self._items: OrderedDict[Hashable, Any] = OrderedDict()
        self._lock = threading.Lock()
        self.hits = 0
        self.misses = 0

    def get_or_build(self, key: Hashable, build: Callable[[], T]) -> T:
        with self._lock:
            if key in self._items:
                self._items.move_to_end(key)
                self.hits += 1
                value: T = self._items[key]
                return value
            self.misses += 1
        value = build()  # outside the lock: building may take seconds
        with self._lock:
            if key in self._items:  # another thread built it meanwhile: keep one
                value = self._items[key]
            else:
                self._items[key] = value
                while len(self._items) > self.maxsize:
                    self._items.popitem(last=False)
        return value

    def clear(self) -> None:
        with self._lock:
            self._items.clear()
            self.hits = self.misses = 0

    def __len__(self) -> int:
        return len(self._items)
