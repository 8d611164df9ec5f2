"""The per-process design cache shared by every task: controllers, robust Ks and other designs that
are deterministic in their key, built once per process and kept for later chunks (the local pool's
``warm_up`` fills it before the fork, so forked workers inherit it).

The cache holds at most ``MAX_DESIGNS`` entries and evicts the least recently used one, so a
long-lived Dask worker running many studies stays bounded. A key is a tuple whose first element is
its kind (``"law"``, ``"robust-K"``, ...); ``entries(kind)`` lists the designs of one kind.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Callable, Hashable

MAX_DESIGNS = 64  # designs one process keeps (all kinds together)


class DesignCache:
    """A bounded least-recently-used map from design key to design.

    Parameters: ``size`` — the most entries kept (≥ 1)."""

    def __init__(self, size: int = MAX_DESIGNS):
        self.size = size
        self._items: OrderedDict = OrderedDict()

    def get(self, key: tuple, build: Callable[[], object]):
        """The design under ``key``, built by ``build()`` on first use; a build that raises stores
        nothing (the exception propagates). Returns the design."""
        if key in self._items:
            self._items.move_to_end(key)
            return self._items[key]
        design = build()
        self._items[key] = design
        while len(self._items) > self.size:
            self._items.popitem(last=False)
        return design

    def __contains__(self, key: Hashable) -> bool:
        return key in self._items

    def __len__(self) -> int:
        return len(self._items)

    def entries(self, kind: str | None = None) -> dict:
        """The cached designs (all, or only keys whose first element is ``kind``): key → design."""
        return {k: v for k, v in self._items.items() if kind is None or k[0] == kind}

    def clear(self) -> None:
        """Forget every design."""
        self._items.clear()


CACHE = DesignCache()  # this process's cache; tests may replace it with a fresh DesignCache


def cached(key: tuple, build: Callable[[], object]):
    """``build()`` once per process for ``key`` (a tuple starting with its kind), from ``CACHE``."""
    return CACHE.get(key, build)


def is_cached(key: tuple) -> bool:
    """Whether ``CACHE`` holds a design under ``key``."""
    return key in CACHE


def entries(kind: str | None = None) -> dict:
    """The designs in this process's cache, optionally of one kind: key → design."""
    return CACHE.entries(kind)


def clear() -> None:
    """Empty this process's design cache."""
    CACHE.clear()
