"""Reward iteration optimisation (ARCS module 1): the search loop, its executors and transcripts."""

from arcs.search.config import SearchConfig
from arcs.search.executors import EXECUTORS, Executor, LocalExecutor, RayExecutor, make_executor
from arcs.search.loop import RewardSearch, SearchResult, run_search

__all__ = ["EXECUTORS", "Executor", "LocalExecutor", "RayExecutor", "RewardSearch", "SearchConfig", "SearchResult",
           "make_executor", "run_search"]
