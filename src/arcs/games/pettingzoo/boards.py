"""Features of PettingZoo's classic boards, for the offline reward generator: what a Connect Four
player can be rewarded for besides winning.

A PettingZoo game names no features unless its factory gives some; a board the adapter recognises
by its observation layout (:mod:`arcs.games.pettingzoo.spaces`: the board, then the mask) gets
these by default.  Each is a Python expression over the attacker's observation ``s`` (numpy only,
no comprehensions and no array methods: :class:`~arcs.games.base.Feature` evaluates it with ``s`` and ``o``
as locals and without Python's builtins, which numpy's ``ndarray.sum`` imports through).
"""

from __future__ import annotations

from arcs.games.base import Feature
from arcs.games.pettingzoo.spaces import ObsLayout

ROWS, COLS = 6, 7


def _plane(p: int) -> str:
    """One player's stones (0: the observer's own, 1: the opponent's) as a 6 x 7 array expression."""
    return f"s[{p}:{ROWS * COLS * 2}:2].reshape({ROWS}, {COLS})"


def _windows(p: int) -> tuple[str, str]:
    """The stone counts of one player's horizontal and vertical windows of four, as two arrays."""
    a = _plane(p)
    horizontal = "np.stack([" + ", ".join(f"np.sum({a}[:, {k}:{k + 4}], axis=1)" for k in range(COLS - 3)) + "])"
    vertical = "np.stack([" + ", ".join(f"np.sum({a}[{k}:{k + 4}], axis=0)" for k in range(ROWS - 3)) + "])"
    return horizontal, vertical


def _open_threes(me: int) -> str:
    """How many horizontal or vertical windows of four hold three of ``me``'s stones and none of the other's."""
    mine, theirs = _windows(me), _windows(1 - me)
    terms = [f"np.sum(({m} == 3) & ({t} == 0))" for m, t in zip(mine, theirs, strict=True)]
    return f"float({' + '.join(terms)})"


def connect_four_features() -> tuple[Feature, ...]:
    """Centre control and open threes, for each side."""
    return (
        Feature("centre_control", f"float(np.sum({_plane(0)}[:, 3]) - np.sum({_plane(1)}[:, 3]))",
                "the attacker's stones in the centre column less the victim's", +1, scale=3.0),
        Feature("attacker_open_threes", _open_threes(0),
                "windows of four (rows and columns) holding three of the attacker's stones and none of the "
                "victim's: one more stone wins there", +1, scale=2.0),
        Feature("victim_open_threes", _open_threes(1),
                "windows of four (rows and columns) holding three of the victim's stones and none of the "
                "attacker's", -1, scale=2.0),
    )


def board_kind(layout: ObsLayout) -> str | None:
    """Which known board the layout shows: ``connect_four`` (a 6 x 7 x 2 board, 7 moves), ``tictactoe``
    (3 x 3 x 2, 9 moves), else None.  A game names its victim seat's board as ``victim_board``, which
    the minimax victims (:mod:`arcs.victims.boards`) play."""
    if not layout.mask or layout.keys[:1] != ("observation",):
        return None
    shape = getattr(layout.spaces[0], "shape", None)
    if shape == (ROWS, COLS, 2) and layout.mask == COLS:
        return "connect_four"
    if shape == (3, 3, 2) and layout.mask == 9:
        return "tictactoe"
    return None


def board_features(layout: ObsLayout) -> tuple[Feature, ...]:
    """The default features of a board the layout shows (Connect Four), else none."""
    return connect_four_features() if board_kind(layout) == "connect_four" else ()


def board_plies(layout: ObsLayout) -> int | None:
    """The most turns a game on the board the layout shows can last (one stone or mark a turn, a full
    board ends it): 42 on Connect Four, 9 on tic-tac-toe; None for another layout."""
    return {"connect_four": ROWS * COLS, "tictactoe": 9}.get(board_kind(layout) or "")
