"""Prompt rendering from the editable templates in ``arcs/llm/templates/*.txt``.

Templates use ``string.Template`` placeholders (``$name``), so reward code with
braces can be pasted in unchanged.  A directory given as ``template_dir``
overrides any template file it holds; missing files fall back to the shipped ones.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from string import Template
from typing import Any

from arcs.errors import ArcsError
from arcs.games.base import Game
from arcs.llm.base import CandidateView

TEMPLATE_NAMES = ("system", "signature", "base", "generate", "history", "failures", "retry", "evaluate",
                  "candidate")


class Templates:
    """The prompt templates, loaded once."""

    def __init__(self, template_dir: str | Path | None = None) -> None:
        self.text: dict[str, str] = {}
        shipped = resources.files("arcs.llm") / "templates"
        for name in TEMPLATE_NAMES:
            override = Path(template_dir) / f"{name}.txt" if template_dir else None
            if override is not None and override.is_file():
                self.text[name] = override.read_text()
            else:
                self.text[name] = (shipped / f"{name}.txt").read_text()

    def render(self, name: str, **values: Any) -> str:
        try:
            return Template(self.text[name]).substitute(**values)
        except (KeyError, ValueError) as exc:
            raise ArcsError(f"prompt template {name}.txt has an unknown or broken placeholder: {exc}") from None


def format_details(feedback: list[dict[str, Any]]) -> str:
    """Checkpoints as the paper's per-checkpoint dictionaries, one line each, in two labelled blocks:
    what the tool measured, then the reward's own components (names the generated code chose), so
    that no component can read as one of the tool's measurements."""
    if not feedback:
        return "(no finished episodes were recorded)"
    measured, components = [], []
    for row in feedback:
        d: dict[str, Any] = {"timesteps": int(row.get("timesteps", 0)),
                             "step": round(float(row.get("episode_length", 0.0)), 1),
                             "totalreward": round(float(row.get("total_reward", 0.0)), 4),
                             "groundreward": round(float(row.get("game_reward", 0.0)), 4),
                             "winning_rate": round(float(row.get("win_rate", 0.0)), 3)}
        measured.append(str(d))
        comps = {k: round(float(v), 4) for k, v in (row.get("components") or {}).items()}
        if comps:
            components.append(str({"timesteps": d["timesteps"], "components": comps}))
    out = [MEASURED_LABEL, *measured]
    if components:
        out += [COMPONENTS_LABEL, *components]
    return "\n".join(out)


MEASURED_LABEL = "Measured by the training tool at each checkpoint:"
COMPONENTS_LABEL = ("The reward function's own components at the same checkpoints (names chosen by the reward "
                    "code; they are not measurements):")


def describe_candidate(view: CandidateView) -> str:
    """A candidate's code plus its feedback (or its error) as prompt text."""
    parts = []
    if view.code:
        parts.append(f"```python\n{view.code.strip()}\n```")
    if view.error:
        parts.append(f"It failed: {view.error}")
    if view.feedback:
        parts.append("Training feedback:\n" + format_details(view.feedback))
    return "\n\n".join(parts) if parts else "(nothing recorded)"


class PromptBuilder:
    """Builds the generator's and the evaluator's prompts for one game."""

    def __init__(self, game: Game, templates: Templates | None = None) -> None:
        self.templates = templates or Templates()
        self.description = game.describe()
        self.game_text = self.description.as_text().strip()
        self.base = self.templates.render("base", game_text=self.game_text,
                                          signature=self.templates.render("signature").strip())

    @property
    def system(self) -> str:
        return self.templates.render("system").strip()

    def generation(self, best: CandidateView | None, failures: list[CandidateView],
                   previous_error: str | None = None) -> str:
        """Round 1: static information only; later rounds add the best reward + feedback and failures."""
        t = self.templates
        history = ""
        if best is not None and best.code:
            history = t.render("history", label=best.label, code=best.code.strip(), n=len(best.feedback),
                               details=format_details(best.feedback))
        fails = ""
        if failures:
            items = "\n".join(f"- {f.label}: {f.error}" for f in failures if f.error)
            fails = t.render("failures", items=items) if items else ""
        retry = t.render("retry", error=previous_error) if previous_error else ""
        return t.render("generate", base=self.base, history=history, failures=fails, retry=retry).strip() + "\n"

    def evaluation(self, candidates: list[CandidateView]) -> str:
        """All candidates (index order) with their feedback, for the evaluator."""
        t = self.templates
        blocks = [t.render("candidate", index=i, label=c.label, body=describe_candidate(c)).strip()
                  for i, c in enumerate(candidates)]
        return t.render("evaluate", game_text=self.game_text, candidates="\n\n".join(blocks)).strip() + "\n"
