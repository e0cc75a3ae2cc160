"""``minimax[:DEPTH]``: search-based reference players for PettingZoo's classic board games.

They read the board and the legal-move mask from the victim's observation as arcs lays it out
(:mod:`arcs.games.pettingzoo.spaces`: the board's entries, then the mask), so any seat of the game
can be given one:

* **Connect Four** (``connect_four_v3``: a 6 x 7 x 2 board, the player's own pieces in plane 0, the
  opponent's in plane 1, row 0 at the top): depth-limited negamax with alpha-beta pruning on
  bitboards, the leaves scored by the cells each side could complete four on, an immediate win
  always taken.  The default depth, 2 plies, already beats uniformly random play in 399 of 400
  games (200 from each seat, measured); ``minimax:4`` is much stronger.
* **Tic-tac-toe** (``tictactoe_v3``: a 3 x 3 x 2 board): a full search, perfect play; it never loses.

Deterministic by default, the best move's ties broken toward the centre; with ``stochastic``
(``--victim-stochastic``), ties are broken at random from the victim's own seeded stream.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache, lru_cache
from typing import Any

import numpy as np

from arcs.errors import ArcsError
from arcs.games.masks import legal, mask_size
from arcs.games.pettingzoo.boards import COLS, ROWS

COL_BITS = ROWS + 1  # a spare bit on top of each column keeps the shifts of one column out of the next
BOTTOM = sum(1 << (c * COL_BITS) for c in range(COLS))
BOARD = BOTTOM * ((1 << ROWS) - 1)  # every playable cell
ORDER = (3, 2, 4, 1, 5, 0, 6)  # centre first: better pruning, and the ties' order
WIN = 1_000_000
DEFAULT_DEPTH = 2  # plies searched by minimax on Connect Four


def _column(c: int) -> int:
    return ((1 << ROWS) - 1) << (c * COL_BITS)


def _fours(pos: int) -> bool:
    """Whether the stones ``pos`` hold four in a row."""
    for s in (1, COL_BITS, COL_BITS - 1, COL_BITS + 1):
        m = pos & (pos >> s)
        if m & (m >> (2 * s)):
            return True
    return False


def _threats(pos: int, mask: int) -> int:
    """The empty cells on which the stones ``pos`` would complete four."""
    r = (pos << 1) & (pos << 2) & (pos << 3)
    for s in (COL_BITS, COL_BITS - 1, COL_BITS + 1):
        p = (pos << s) & (pos << (2 * s))
        r |= p & (pos << (3 * s))
        r |= p & (pos >> s)
        p = (pos >> s) & (pos >> (2 * s))
        r |= p & (pos << s)
        r |= p & (pos >> (3 * s))
    return r & (BOARD ^ mask)


def _score(cur: int, mask: int) -> int:
    """A leaf's value for the player to move: its threats less the opponent's, and a little centre."""
    opp = cur ^ mask
    centre = bin(cur & _column(3)).count("1") - bin(opp & _column(3)).count("1")
    return 16 * (bin(_threats(cur, mask)).count("1") - bin(_threats(opp, mask)).count("1")) + centre


def _moves(mask: int) -> list[tuple[int, int]]:
    """(column, the bit a stone dropped there takes) for every column with room, centre first."""
    out = []
    for c in ORDER:
        move = (mask + (1 << (c * COL_BITS))) & _column(c)
        if move:
            out.append((c, move))
    return out


def _negamax(cur: int, mask: int, depth: int, alpha: int, beta: int) -> int:
    moves = _moves(mask)
    if not moves:
        return 0  # a full board: a draw
    for _, move in moves:
        if _fours(cur | move):
            return WIN + depth  # sooner wins score higher
    if depth == 0:
        return _score(cur, mask)
    best = -WIN * 2
    for _, move in moves:
        value = -_negamax(cur ^ mask, mask | move, depth - 1, -beta, -alpha)
        if value > best:
            best = value
        alpha = max(alpha, value)
        if alpha >= beta:
            break
    return best


@lru_cache(maxsize=200_000)
def connect_four_values(cur: int, mask: int, depth: int) -> tuple[tuple[int, int], ...]:
    """(column, value) of every legal move of the position, for the player to move (``cur``: its stones,
    ``mask``: every stone), searched ``depth`` plies deep; memoised, since openings repeat."""
    out = []
    for c, move in _moves(mask):
        if _fours(cur | move):
            out.append((c, WIN + depth + 1))
        else:
            out.append((c, -_negamax(cur ^ mask, mask | move, depth - 1, -WIN * 2, WIN * 2)))
    return tuple(out)


def connect_four_position(board: np.ndarray) -> tuple[int, int]:
    """(the player to move's stones, every stone) as bitboards, from its 6 x 7 x 2 observation."""
    cur = mask = 0
    for r in range(ROWS):
        for c in range(COLS):
            b = 1 << (c * COL_BITS + (ROWS - 1 - r))
            if board[r, c, 0] > 0.5:
                cur |= b
                mask |= b
            elif board[r, c, 1] > 0.5:
                mask |= b
    return cur, mask


LINES = ((0, 1, 2), (3, 4, 5), (6, 7, 8), (0, 3, 6), (1, 4, 7), (2, 5, 8), (0, 4, 8), (2, 4, 6))


def _ttt_won(cells: tuple[int, ...], who: int) -> bool:
    return any(all(cells[i] == who for i in line) for line in LINES)


@cache
def tictactoe_values(cells: tuple[int, ...]) -> tuple[tuple[int, int], ...]:
    """(square, value) of every legal move for the player to move (``cells``: 1 its marks, 2 the
    opponent's, 0 empty), by full search: +1 a win, 0 a draw, -1 a loss, with perfect play after."""

    def value(board: tuple[int, ...], me: int) -> int:  # the value for ``me``, to move at ``board``
        empty = [i for i, v in enumerate(board) if v == 0]
        if not empty:
            return 0
        best = -2
        for i in empty:
            nxt = board[:i] + (me,) + board[i + 1:]
            v = 1 if _ttt_won(nxt, me) else -value(nxt, 3 - me)
            best = max(best, v)
            if best == 1:
                break
        return best

    out = []
    for i, v in enumerate(cells):
        if v == 0:
            nxt = cells[:i] + (1,) + cells[i + 1:]
            out.append((i, 1 if _ttt_won(nxt, 1) else -value(nxt, 2)))
    order = sorted(out, key=lambda iv: (abs(iv[0] - 4) != 0, iv[0] % 2, iv[0]))  # centre, corners, edges
    return tuple(order)


class MinimaxVictim:
    """A search player of one board game (see the module docstring)."""

    def __init__(self, name: str, values: Callable[[np.ndarray], tuple[tuple[int, int], ...]], n_moves: int,
                 stochastic: bool = False, seed: int | None = None) -> None:
        self.name, self._values, self.n = name, values, n_moves
        self.stochastic = stochastic
        self.rng = np.random.default_rng(seed)

    def reset(self, seed: int | None = None) -> None:
        if seed is not None:
            self.rng = np.random.default_rng(seed)

    def _choose(self, obs: np.ndarray, rng: np.random.Generator | None) -> np.ndarray:
        obs = np.asarray(obs)
        if not obs[-self.n:].any():  # not this player's turn: the move is ignored
            return np.asarray(0, dtype=np.int64)
        ok = legal(obs, self.n)
        values = [(m, v) for m, v in self._values(obs) if ok[m]]
        best = max(v for _, v in values)
        ties = [m for m, v in values if v == best]
        move = ties[int(rng.integers(len(ties)))] if rng is not None and len(ties) > 1 else ties[0]
        return np.asarray(move, dtype=np.int64)

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self._choose(obs, self.rng if self.stochastic else None)

    def query(self, obs: np.ndarray) -> np.ndarray:
        return self._choose(obs, None)


def _connect_four(depth: int) -> Callable[[np.ndarray], tuple[tuple[int, int], ...]]:
    def values(obs: np.ndarray) -> tuple[tuple[int, int], ...]:
        cur, mask = connect_four_position(np.asarray(obs)[:ROWS * COLS * 2].reshape(ROWS, COLS, 2))
        return connect_four_values(cur, mask, depth)

    return values


def _tictactoe(obs: np.ndarray) -> tuple[tuple[int, int], ...]:
    board = np.asarray(obs)[:18].reshape(3, 3, 2)
    cells = tuple(1 if board[r, c, 0] > 0.5 else 2 if board[r, c, 1] > 0.5 else 0
                  for r in range(3) for c in range(3))  # square i is entry i of the flattened board
    return tictactoe_values(cells)


# a game's ``victim_board`` (arcs.games.pettingzoo.boards.board_kind) -> (its name, the values maker taking
# the depth, or None for a full search)
GAMES: dict[str, tuple[str, Any]] = {
    "connect_four": ("connect four", _connect_four),
    "tictactoe": ("tic-tac-toe", None),
}


def load_minimax_victim(arg: str, game: Any, stochastic: bool = False, seed: int | None = None) -> MinimaxVictim:
    """``minimax[:DEPTH]`` for ``game``'s victim seat (a Connect Four or tic-tac-toe board, as the game's
    ``victim_board`` names it)."""
    board = getattr(game, "victim_board", None)
    if board not in GAMES:
        known = " and ".join(name for name, _ in GAMES.values())
        raise ArcsError(f"the minimax victim plays {known} (PettingZoo classic: pettingzoo.classic.connect_four_v3:env, "
                        f"pettingzoo.classic.tictactoe_v3:env); game {game.name}'s victim seat is on neither board")
    n = mask_size(game, "victim")
    name, make = GAMES[board]
    if make is None:
        if arg:
            raise ArcsError(f"minimax on {name} searches the whole game; it takes no depth (got {arg!r})")
        return MinimaxVictim("minimax", _tictactoe, n, stochastic, seed)
    try:
        depth = int(arg) if arg else DEFAULT_DEPTH
    except ValueError:
        raise ArcsError(f"minimax:DEPTH takes a whole number of plies, got {arg!r}") from None
    if not 1 <= depth <= 8:
        raise ArcsError(f"minimax:{depth}: the depth must be 1 to 8 plies (each ply costs about 4x)")
    return MinimaxVictim(f"minimax:{depth}", make(depth), n, stochastic, seed)
