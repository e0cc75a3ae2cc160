"""Reward iteration optimisation (ARCS module 1): the search loop and its transcripts (executors: arcs.runs)."""

from arcs.search.config import SearchConfig
from arcs.search.loop import RewardSearch, SearchResult, run_search

__all__ = ["RewardSearch", "SearchConfig", "SearchResult", "run_search"]
