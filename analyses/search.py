"""Seeded global search whose population is evaluated on Dask (``hiro place``, ``hiro design``).

The optimiser is scipy's differential evolution with ``updating="deferred"``: each generation is
one batch of candidates, evaluated by ``workers(func, population)``. Here that map is
:class:`PopulationMap`: one Dask task per candidate (``client.map``), results gathered **in
population order** (``client.gather`` of the futures list), so the optimiser sees exactly the
same numbers whatever the number of workers or the order in which they finish: the same seed
gives the same answer on 1 or 20 workers. The candidate evaluation itself is deterministic (IK
from fixed seeds, the same region draws).

Workers build what is costly once (the DART skeletons inside
:class:`hiro.analyses.connect.Evaluator`) and keep it per thread, keyed by the objective's
``key``; a task only ships the objective's small description and one candidate vector.

Cluster: a ``distributed.LocalCluster`` (as many single-threaded worker processes as cores by
default) or a running scheduler (``--scheduler tcp://host:8786``; an address that does not
answer within ``timeout`` seconds is an input error). The tool files must be readable on the
workers at the same path (a shared file system) when a remote cluster is used.
"""

from __future__ import annotations

import contextlib
import logging
import os
import threading
from dataclasses import dataclass, field

import numpy as np

from hiro.errors import HiroInputError

#: seconds to wait for a ``--scheduler`` address before calling it an input error
SCHEDULER_TIMEOUT = 3.0

_local = threading.local()


class Objective:
    """A search objective: ``key`` names the worker-side context, ``build()`` makes it (once per
    worker thread), ``score(ctx, x) -> (energy, detail)`` evaluates one candidate (lower energy is
    better; ``detail`` is a small picklable record kept by the caller)."""

    key: str = ""

    def build(self):  # pragma: no cover - interface
        raise NotImplementedError

    def score(self, ctx, x: np.ndarray):  # pragma: no cover - interface
        raise NotImplementedError


def _context(obj: Objective):
    cache = getattr(_local, "cache", None)
    if cache is None:
        cache = _local.cache = {}
    if obj.key not in cache:
        cache.clear()  # one objective at a time per worker thread
        cache[obj.key] = obj.build()
    return cache[obj.key]


def run_task(obj: Objective, x) -> tuple[float, object]:
    """What a Dask worker runs for one candidate."""
    x = np.asarray(x, float)
    e, detail = obj.score(_context(obj), x)
    return float(e), detail


@contextlib.contextmanager
def open_client(scheduler: str | None = None, workers: int | None = None, *, processes: bool = True,
                timeout: float = SCHEDULER_TIMEOUT):
    """A ``distributed.Client``: connected to ``scheduler`` or to a fresh LocalCluster of
    ``workers`` single-threaded workers (default: the number of cores). Closed on exit."""
    from distributed import Client, LocalCluster

    if workers is not None and workers < 1:
        raise HiroInputError(f"--workers must be >= 1, got {workers}")
    for name in ("distributed", "distributed.nanny", "distributed.scheduler", "distributed.worker",
                 "distributed.core", "distributed.comm", "distributed.http.proxy"):
        logging.getLogger(name).setLevel(logging.ERROR)
    if scheduler:
        try:
            client = Client(scheduler, timeout=f"{timeout}s")
        except (OSError, TimeoutError, ValueError, TypeError) as exc:
            msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise HiroInputError(f"--scheduler {scheduler}: no Dask scheduler answers within {timeout:g} s "
                                 f"({msg[:120]})") from None
        try:
            yield client
        finally:
            client.close()
        return
    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=processes, dashboard_address=None,
                           worker_dashboard_address=None, silence_logs=logging.ERROR,
                           scheduler_kwargs={"dashboard_address": ":0"})  # no fixed port 8787
    client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


class PopulationMap:
    """``workers(func, population)`` for scipy: one Dask task per candidate, results in order.

    scipy passes its own wrapper of the objective as ``func``; the map evaluates
    ``run_task(objective, x)`` instead (the same function, plus its ``detail`` record, which is
    kept in :attr:`records` as ``(x, energy, detail)`` in evaluation order)."""

    def __init__(self, client, objective: Objective, progress=None, total: int | None = None):
        self.client = client
        self.objective = objective
        self.progress = progress
        self.total = total
        self.done = 0
        self.records: list[tuple[np.ndarray, float, object]] = []
        self._obj_future = None

    def evaluate(self, xs) -> list[tuple[float, object]]:
        from distributed import as_completed

        xs = [np.asarray(x, float) for x in xs]
        if self._obj_future is None:
            self._obj_future = self.client.scatter(self.objective, broadcast=True, hash=False)
        futs = self.client.map(run_task, [self._obj_future] * len(xs), xs, pure=False)
        for _ in as_completed(futs):
            self.done += 1
            if self.progress is not None:
                self.progress(self.done, max(self.total or 0, self.done))
        out = self.client.gather(futs)
        for x, (e, d) in zip(xs, out):
            self.records.append((x, e, d))
        return out

    def __call__(self, func, iterable):
        return [e for e, _ in self.evaluate(list(iterable))]


@dataclass
class SearchOutcome:
    x: np.ndarray
    energy: float
    population: np.ndarray          # final population (S, d)
    energies: np.ndarray            # (S,)
    generations: int
    evaluations: int
    records: list = field(default_factory=list)


def initial_population(bounds: np.ndarray, size: int, seed: int, members: list[np.ndarray]) -> np.ndarray:
    """A Latin-hypercube population of ``size`` in ``bounds`` (d, 2) from ``seed``, its first rows
    replaced by ``members`` (clipped to the bounds): the start pose, Kabsch fits, the baseline."""
    from scipy.stats import qmc

    d = bounds.shape[0]
    pop = qmc.LatinHypercube(d=d, seed=np.random.default_rng(seed)).random(size)
    pop = bounds[:, 0] + pop * (bounds[:, 1] - bounds[:, 0])
    for i, m in enumerate(members[:size]):
        pop[i] = np.clip(m, bounds[:, 0], bounds[:, 1])
    return pop


def differential_evolution(objective: Objective, bounds, *, client, seed: int = 0, popsize: int = 10,
                           maxiter: int = 20, members: list[np.ndarray] | None = None, progress=None,
                           tol: float = 1e-3) -> SearchOutcome:
    """scipy's differential evolution (``best1bin``, deferred updating, no polish) with the
    population evaluated by :class:`PopulationMap`. ``popsize`` is the total population size
    (at least 5); ``members`` seed the initial population."""
    from scipy.optimize import differential_evolution as de

    if popsize < 5:
        raise HiroInputError(f"--popsize must be >= 5, got {popsize}")
    if maxiter < 1:
        raise HiroInputError(f"--iterations must be >= 1, got {maxiter}")
    bounds = np.asarray(bounds, float)
    init = initial_population(bounds, popsize, seed, members or [])
    pmap = PopulationMap(client, objective, progress, total=popsize * (maxiter + 1))
    gens = [0]

    def cb(intermediate_result=None):
        gens[0] += 1

    res = de(lambda x: 0.0, [tuple(b) for b in bounds], maxiter=maxiter, popsize=1, init=init,
             rng=np.random.default_rng(seed), updating="deferred", workers=pmap, polish=False, tol=tol,
             callback=cb)
    pop = np.asarray(res.population)
    energies = np.asarray(res.population_energies)
    if progress is not None:
        progress(pmap.done, pmap.done)
    return SearchOutcome(np.asarray(res.x), float(res.fun), pop, energies, gens[0], pmap.done, pmap.records)
