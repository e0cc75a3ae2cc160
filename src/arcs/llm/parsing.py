"""Reading backends' answers: the reward code of a generation, the choice of an evaluation."""

from __future__ import annotations

import json
import re
from dataclasses import dataclass

_FENCE = re.compile(r"```[ \t]*([A-Za-z0-9_+-]*)[^\n]*\n(.*?)```", re.DOTALL)


class ParseError(ValueError):
    """An answer from which no code (or no choice) could be read."""


def extract_code(text: str) -> str:
    """The reward code in an answer: the fenced block that defines ``RewardCalculator``.

    Prefers a block with ``class RewardCalculator``; else the only python block;
    else the whole answer when it itself starts with code defining the class.
    """
    if not isinstance(text, str) or not text.strip():
        raise ParseError("the answer is empty")
    blocks = [(lang.lower(), body) for lang, body in _FENCE.findall(text)]
    with_class = [b for _, b in blocks if "class RewardCalculator" in b]
    if with_class:
        return max(with_class, key=len).strip() + "\n"
    py = [b for lang, b in blocks if lang in ("python", "py", "")]
    if len(py) == 1 and py[0].strip():
        return py[0].strip() + "\n"
    stripped = text.strip()
    if "class RewardCalculator" in stripped and not blocks and re.match(
            r"^(import |from |class |#|\"\"\"|'''|[A-Za-z_]+\s*=)", stripped):
        return stripped + "\n"
    if blocks:
        raise ParseError("the answer's code block does not define class RewardCalculator")
    raise ParseError("the answer holds no ```python code block with class RewardCalculator")


@dataclass(frozen=True)
class Choice:
    """The evaluator's pick: an index into the candidates shown, and its reason."""

    index: int
    reason: str


def parse_choice(text: str, n: int) -> Choice:
    """Read ``{"best": i, "reason": "..."}`` (anywhere in the answer) with ``0 <= i < n``."""
    if not isinstance(text, str) or not text.strip():
        raise ParseError("the evaluator's answer is empty")
    candidates = [body for _, body in _FENCE.findall(text)] + [text]
    for chunk in candidates:
        for m in re.finditer(r"\{[^{}]*\}", chunk, re.DOTALL):
            try:
                obj = json.loads(m.group(0))
            except json.JSONDecodeError:
                continue
            if not isinstance(obj, dict):
                continue
            key = next((k for k in ("best", "index", "best_index", "choice") if k in obj), None)
            if key is None:
                continue
            value = obj[key]
            if isinstance(value, bool) or not isinstance(value, (int, float, str)):
                raise ParseError(f"the evaluator's {key!r} is not an index: {value!r}")
            try:
                idx = int(value)
            except ValueError:
                raise ParseError(f"the evaluator's {key!r} is not an index: {value!r}") from None
            if not 0 <= idx < n:
                raise ParseError(f"the evaluator named candidate {idx}, but there are only {n} (0-{n - 1})")
            return Choice(idx, str(obj.get("reason", ""))[:1000])
    raise ParseError('the evaluator\'s answer holds no JSON object like {"best": 0, "reason": "..."}')
