"""Which objects, and how many views of each, make up a synthetic dataset.

Labels are per object and follow from its type, flags and material (the catalogue's rules);
what the planner chooses is *which* objects to include. It draws a pool of candidate instances
per type, then a seeded local search (simulated annealing) picks ``n_objects`` of them and gives
each 2 or 3 views so that the per-affordance positive counts over captures come close to the
targets (by default the paper's Table 1, scaled to ``n_captures``). Every type keeps at least
one instance when there is room, so each affordance is carried by several types.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from affordlearn.synth.catalogue import AFFORDANCES, CATALOGUE, PAPER_COUNTS, Instance, label_vector, sample_instance

PAPER_N_CAPTURES = 266  # the counts of Table 1 are positives out of 265-266 captures


@dataclass(frozen=True)
class DatasetPlan:
    """Objects (in folder order), their folder names and their number of views."""

    instances: tuple
    object_ids: tuple
    views: tuple

    @property
    def n_captures(self) -> int:
        return int(sum(self.views))


def tolerance(target: float) -> float:
    """Allowed deviation of a positive count: 20 % of the target, or 3, whichever is larger."""
    return max(3.0, 0.2 * target)


def scaled_targets(n_captures: int, targets: dict | None = None) -> np.ndarray:
    """Target positive counts per affordance for a dataset of ``n_captures``."""
    targets = PAPER_COUNTS if targets is None else targets
    return np.array([targets[a] for a in AFFORDANCES], float) * n_captures / PAPER_N_CAPTURES


def _cost(counts: np.ndarray, targets: np.ndarray, tol: np.ndarray) -> float:
    z = (counts - targets) / tol
    # Quadratic inside the tolerance, steeply more outside: first get everything in range.
    return float(np.sum(z**2 + 20.0 * np.maximum(np.abs(z) - 0.8, 0) ** 2))


def plan_dataset(n_objects: int, n_captures: int, seed: int, *, targets: dict | None = None,
                 pool_per_type: int = 16, iterations: int = 20000, types: list | None = None,
                 min_per_type: int = 1) -> DatasetPlan:
    """Choose objects and views so per-affordance capture counts approach the targets.

    Parameters
    ----------
    n_objects, n_captures : int
        ``2 * n_objects <= n_captures <= 3 * n_objects`` (each object gets 2 or 3 views).
    seed : int
        Seeds the candidate pool and the search: same arguments, same plan.
    targets : dict affordance -> count, optional
        Positive counts for a 266-capture dataset (default: the paper's Table 1), scaled.
    min_per_type : int
        Every object type keeps at least this many instances (at most ``pool_per_type``), so the
        count matching cannot leave a type with one object. With fewer than ``len(types)`` objects and
        ``min_per_type=1``, types may be missing (a small test set); more needs enough objects.
    """
    if not 2 * n_objects <= n_captures <= 3 * n_objects:
        raise ValueError(f"n_captures={n_captures} needs 2-3 views per object for n_objects={n_objects}")
    types = list(CATALOGUE) if types is None else list(types)
    if not 1 <= min_per_type <= pool_per_type:
        raise ValueError(f"min_per_type={min_per_type}: expected 1 to pool_per_type={pool_per_type}")
    if min_per_type > 1 and n_objects < min_per_type * len(types):
        raise ValueError(f"min_per_type={min_per_type} needs n_objects >= {min_per_type * len(types)} "
                         f"({len(types)} types), got {n_objects}")
    rng = np.random.default_rng(np.random.SeedSequence([seed, 11]))
    pool: list[Instance] = [sample_instance(t, rng) for t in types for _ in range(pool_per_type)]
    pool_type = np.repeat(np.arange(len(types)), pool_per_type)
    L = np.array([label_vector(inst.labels) for inst in pool], float)
    weight = np.array([CATALOGUE[types[k]].weight for k in pool_type], float)
    weight /= weight.sum()

    target = scaled_targets(n_captures, targets)
    tol = np.array([tolerance(t) for t in target]) * max(n_captures / PAPER_N_CAPTURES, 0.05)
    keep_types = n_objects >= len(types)

    if keep_types:
        chosen = [k * pool_per_type + m for k in range(len(types)) for m in range(min_per_type)]
        rest = rng.choice(len(pool), size=n_objects - len(chosen), replace=False, p=weight)
        chosen += [int(j) for j in rest if j not in chosen]
        while len(chosen) < n_objects:
            j = int(rng.choice(len(pool), p=weight))
            if j not in chosen:
                chosen.append(j)
    else:
        chosen = [int(j) for j in rng.choice(len(pool), size=n_objects, replace=False, p=weight)]
    chosen = np.array(chosen)
    views = np.full(n_objects, 2)
    views[rng.permutation(n_objects)[: n_captures - 2 * n_objects]] = 3

    in_use = np.zeros(len(pool), bool)
    in_use[chosen] = True
    per_type = np.bincount(pool_type[chosen], minlength=len(types))
    counts = (views[:, None] * L[chosen]).sum(axis=0)
    cost = _cost(counts, target, tol)
    temps = np.geomspace(2.0, 0.005, iterations)
    for it in range(iterations):
        if rng.random() < 0.7:
            i = int(rng.integers(n_objects))
            j = int(rng.choice(len(pool), p=weight))
            if in_use[j] or (keep_types and per_type[pool_type[chosen[i]]] == min_per_type and pool_type[j] != pool_type[chosen[i]]):
                continue
            new = counts + views[i] * (L[j] - L[chosen[i]])
            new_cost = _cost(new, target, tol)
            if new_cost <= cost or rng.random() < np.exp((cost - new_cost) / temps[it]):
                in_use[chosen[i]], in_use[j] = False, True
                per_type[pool_type[chosen[i]]] -= 1
                per_type[pool_type[j]] += 1
                chosen[i], counts, cost = j, new, new_cost
        else:
            i, k = (int(x) for x in rng.integers(n_objects, size=2))
            if views[i] == views[k]:
                continue
            new = counts + (views[k] - views[i]) * (L[chosen[i]] - L[chosen[k]])
            new_cost = _cost(new, target, tol)
            if new_cost <= cost or rng.random() < np.exp((cost - new_cost) / temps[it]):
                views[i], views[k] = views[k], views[i]
                counts, cost = new, new_cost

    # Folder order: catalogue order, then pool order; names number instances per type.
    order = sorted(range(n_objects), key=lambda i: (pool_type[chosen[i]], chosen[i]))
    instances, ids, nviews, seen = [], [], [], {}
    for i in order:
        inst = pool[chosen[i]]
        seen[inst.type] = seen.get(inst.type, 0) + 1
        instances.append(inst)
        ids.append(f"{inst.type}{seen[inst.type]:03d}")
        nviews.append(int(views[i]))
    return DatasetPlan(tuple(instances), tuple(ids), tuple(nviews))


def capture_counts(plan: DatasetPlan) -> dict:
    """Positive captures per affordance (every view of an object carries its labels)."""
    total = np.zeros(len(AFFORDANCES), int)
    for inst, v in zip(plan.instances, plan.views):
        total += v * label_vector(inst.labels)
    return dict(zip(AFFORDANCES, total.tolist()))


@dataclass(frozen=True)
class CaptureJob:
    """One capture to render: which object, which view, and the seed of its view."""

    index: int
    capture: str
    object_id: str
    instance: Instance
    view_seed: tuple


def capture_jobs(plan: DatasetPlan, seed: int) -> list[CaptureJob]:
    """Every capture of the plan with its own seed, derived from (seed, object, view) alone,
    so any worker renders any capture identically."""
    jobs = []
    for k, (inst, oid, nv) in enumerate(zip(plan.instances, plan.object_ids, plan.views)):
        for v in range(nv):
            jobs.append(CaptureJob(len(jobs), f"{oid}{v + 1:03d}", oid, inst, (int(seed), 23, k, v)))
    return jobs
