"""The offline reward generator and evaluator.  It is NOT a language model.

It writes ``RewardCalculator`` source from the game's named features
(:meth:`arcs.games.base.Game.features`): shaping terms that are potential
differences ``w * (gamma * f(s2) - f(s1))`` or levels ``w * f(s2)``, terminal
win/loss bonuses, a share of the game's own rewards and an action-energy
penalty, each with a weight.  Round 1 draws diverse designs; later rounds take
the best candidate's code (its ``DESIGN`` literal), read its training feedback
and change it by rules: raise the terminal bonus and add a new term while the
win rate stays near zero, scale down components that dominate the total, drop
or switch components that hardly vary, strengthen terms whose values rise with
the win rate and weaken those that fall, then jitter weights per candidate.

As evaluator it picks the candidate with the best win rate over the last
checkpoints (ties: higher final game reward) and answers in the same JSON the
LLM evaluator must use.  Its answers go through the same parsing, safety
checks and training as an LLM's.
"""

from __future__ import annotations

import ast
import json
import math
import re
from typing import Any

import numpy as np

from arcs.errors import ArcsError
from arcs.games.base import Feature
from arcs.llm.base import CandidateView, EvaluationRequest, GenerationRequest, LLMReply

_SCALAR_MATH = {"sqrt": "math.sqrt", "exp": "math.exp", "log": "math.log", "tanh": "math.tanh",
                "abs": "abs", "sin": "math.sin", "cos": "math.cos", "arctan2": "math.atan2",
                "hypot": "math.hypot", "fabs": "math.fabs"}


def _fast_expr(expr: str) -> str:
    """Rewrite ``np.f(x)`` calls on scalars to ``math``/builtins (numpy scalar calls cost ~1 us each)."""
    tree = ast.parse(expr, mode="eval")

    class T(ast.NodeTransformer):
        def visit_Call(self, node: ast.Call) -> ast.AST:
            self.generic_visit(node)
            f = node.func
            if (isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name) and f.value.id == "np"
                    and f.attr in _SCALAR_MATH):
                new = ast.parse(_SCALAR_MATH[f.attr], mode="eval").body
                return ast.copy_location(ast.Call(func=new, args=node.args, keywords=node.keywords), node)
            return node

    return ast.unparse(T().visit(tree))


def _scalar_version(feature: Feature, rng: np.random.Generator, dim: int) -> str:
    """The feature's expression over Python lists when that gives the same values, else the original."""
    fast = _fast_expr(feature.expr)
    env = {"np": np, "math": math, "__builtins__": {"float": float, "abs": abs, "min": min, "max": max}}
    try:
        for _ in range(5):
            s = rng.standard_normal(dim).astype(np.float32)
            o = rng.standard_normal(dim).astype(np.float32)
            a = float(eval(feature.expr, env, {"s": s, "o": o}))  # noqa: S307 - the game's own expression
            b = float(eval(fast, env, {"s": s.tolist(), "o": o.tolist()}))  # noqa: S307
            if not math.isclose(a, b, rel_tol=1e-4, abs_tol=1e-5):
                return ""
    except Exception:  # noqa: BLE001
        return ""
    return fast


def _ident(name: str) -> str:
    out = re.sub(r"[^0-9a-zA-Z_]", "_", name).strip("_").lower() or "f"
    return out if not out[0].isdigit() else f"f_{out}"


def _component_key(term: dict[str, Any]) -> str:
    """The component name of a design term (within the sandbox's 32-character limit on names)."""
    return f"{'pot' if term['kind'] == 'potential' else 'lvl'}_{_ident(term['feature'])}"[:32].rstrip("_")


# -- designs ---------------------------------------------------------------------------------------


def initial_design(features: tuple[Feature, ...], candidate: int, seed: int) -> dict[str, Any]:
    """A round-1 design; the candidate index picks the family, the seed jitters the weights."""
    rng = np.random.default_rng(seed)
    family = candidate % 4
    names = [f.name for f in features]
    terms: list[dict[str, Any]] = []
    for f in features:
        sign = float(f.good_for_attacker)
        if family == 0:  # potential shaping on every feature
            terms.append({"feature": f.name, "kind": "potential", "weight": round(sign * rng.uniform(0.5, 1.5), 3)})
        elif family == 1:  # small per-step levels on every feature
            terms.append({"feature": f.name, "kind": "level", "weight": round(sign * rng.uniform(0.005, 0.03), 4)})
        elif family == 2 and rng.random() < 0.6:  # a random subset as potentials
            terms.append({"feature": f.name, "kind": "potential", "weight": round(sign * rng.uniform(0.5, 2.0), 3)})
    if family == 3:  # mostly sparse: the two features the game lists first, as potentials
        for name in names[:2]:
            f = next(x for x in features if x.name == name)
            terms.append({"feature": name, "kind": "potential", "weight": round(f.good_for_attacker * 0.5, 3)})
    if not terms and features:
        f = features[int(rng.integers(len(features)))]
        terms.append({"feature": f.name, "kind": "potential", "weight": float(f.good_for_attacker)})
    return {
        "gamma": 0.99,
        "terms": terms,
        "win_bonus": round(float(rng.uniform(5.0, 10.0)), 2),
        "loss_penalty": round(float(-rng.uniform(1.0, 5.0)), 2),
        "game_weight": round(float([0.0, 0.05, 0.3, 0.5][family] * rng.uniform(0.5, 1.5)), 3),
        "energy_weight": round(float(rng.uniform(0.0, 0.01)), 4),
        "notes": [f"round 1, family {family}"],
    }


def _trend(xs: list[float], ys: list[float]) -> float:
    if len(xs) < 3 or np.std(xs) < 1e-12 or np.std(ys) < 1e-12:
        return 0.0
    return float(np.corrcoef(xs, ys)[0, 1])


def refine_design(design: dict[str, Any], feedback: list[dict[str, Any]], features: tuple[Feature, ...],
                  candidate: int, seed: int) -> dict[str, Any]:
    """Change the best design according to its training feedback (rules above), then jitter it."""
    rng = np.random.default_rng(seed)
    d = json.loads(json.dumps(design))
    notes: list[str] = []
    wins = [float(r.get("win_rate", 0.0)) for r in feedback]
    final_win = float(np.mean(wins[-3:])) if wins else 0.0
    comps: dict[str, list[float]] = {}
    for r in feedback:
        for k, v in (r.get("components") or {}).items():
            comps.setdefault(k, []).append(float(v))
    magnitude = {k: float(np.mean(np.abs(v))) for k, v in comps.items()}
    spread = {k: float(np.std(v)) for k, v in comps.items()}
    median_mag = float(np.median(list(magnitude.values()))) if magnitude else 0.0
    kept = []
    for t in d["terms"]:
        key = _component_key(t)
        if key in comps:
            corr = _trend(wins, comps[key])
            if median_mag > 0 and magnitude[key] > 5 * median_mag and len(comps) > 2:
                t["weight"] = round(t["weight"] * 0.5, 4)
                notes.append(f"{key} dominated the total: weight halved")
            if spread[key] < 1e-4 * max(1.0, magnitude[key]):
                if t["kind"] == "level" or rng.random() < 0.5:
                    notes.append(f"{key} hardly varied: dropped")
                    continue
                t["kind"] = "level"
                t["weight"] = round(t["weight"] * 0.05, 4)
                notes.append(f"{key} hardly varied: switched to a level term")
            elif corr > 0.3:
                t["weight"] = round(t["weight"] * 1.3, 4)
                notes.append(f"{key} rose with the win rate (r={corr:.2f}): weight x1.3")
            elif corr < -0.3:
                t["weight"] = round(t["weight"] * 0.7, 4)
                notes.append(f"{key} fell as the win rate rose (r={corr:.2f}): weight x0.7")
        kept.append(t)
    d["terms"] = kept
    if final_win < 0.05:
        d["win_bonus"] = round(min(d["win_bonus"] * 1.5, 50.0), 2)
        notes.append("win rate near zero: win bonus x1.5")
        used = {t["feature"] for t in d["terms"]}
        unused = [f for f in features if f.name not in used]
        if unused:
            f = unused[int(rng.integers(len(unused)))]
            d["terms"].append({"feature": f.name, "kind": "potential", "weight": float(f.good_for_attacker)})
            notes.append(f"added potential term on {f.name}")
    elif final_win > 0.5:
        d["loss_penalty"] = round(d["loss_penalty"] * 1.2, 2)
        notes.append("win rate above 0.5: loss penalty x1.2 to sharpen the terminal signal")
    if "game" in comps and "terminal" in comps and magnitude.get("game", 0) > 3 * max(magnitude["terminal"], 1e-9):
        d["game_weight"] = round(d["game_weight"] * 0.5, 4)
        notes.append("game-reward share dominated the terminal signal: halved")
    sigma = 0.0 if candidate == 0 else 0.15 + 0.1 * candidate  # candidate 0: the rules alone
    for t in d["terms"]:
        t["weight"] = round(float(t["weight"] * math.exp(rng.normal(0.0, sigma))), 4)
    d["win_bonus"] = round(float(d["win_bonus"] * math.exp(rng.normal(0.0, sigma / 2))), 3)
    if candidate == 3 and d["terms"]:  # one candidate tries the other kind for one term
        t = d["terms"][int(rng.integers(len(d["terms"])))]
        t["kind"] = "level" if t["kind"] == "potential" else "potential"
        t["weight"] = round(t["weight"] * (0.03 if t["kind"] == "level" else 30.0), 4)
        notes.append(f"switched {t['feature']} to a {t['kind']} term")
    if not d["terms"] and features:
        f = features[int(rng.integers(len(features)))]
        d["terms"].append({"feature": f.name, "kind": "potential", "weight": float(f.good_for_attacker)})
    d["notes"] = notes or ["no rule fired: weights jittered"]
    return d


def read_design(code: str) -> dict[str, Any] | None:
    """The ``DESIGN = {...}`` literal of offline-written code, or None for other code."""
    try:
        tree = ast.parse(code)
    except SyntaxError:
        return None
    for stmt in tree.body:
        if isinstance(stmt, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "DESIGN" for t in stmt.targets):
            try:
                value = ast.literal_eval(stmt.value)
            except ValueError:
                return None
            return value if isinstance(value, dict) and "terms" in value else None
    return None


def write_code(design: dict[str, Any], features: tuple[Feature, ...], dim: int) -> str:
    """``RewardCalculator`` source for a design (the design itself is embedded as ``DESIGN``)."""
    by_name = {f.name: f for f in features}
    rng = np.random.default_rng(0)
    used = [t for t in design["terms"] if t["feature"] in by_name]
    feats = sorted({t["feature"] for t in used}, key=[f.name for f in features].index)
    fast = {n: _scalar_version(by_name[n], rng, dim) for n in feats}
    use_list = all(fast.values())
    lines = [
        '"""Adversarial reward written by arcs\' offline generator (not an LLM) from the game\'s features."""',
        "",
        "import math",
        "",
        "import numpy as np",
        "",
        f"DESIGN = {design!r}",
        "",
        "",
        "class RewardCalculator:",
        '    """Potential-difference and level shaping terms, terminal bonuses, game-reward share, energy."""',
        "",
        "    def __init__(self):",
        f"        self.gamma = {float(design['gamma'])!r}",
        f"        self.win_bonus = {float(design['win_bonus'])!r}",
        f"        self.loss_penalty = {float(design['loss_penalty'])!r}",
        f"        self.game_weight = {float(design['game_weight'])!r}",
        f"        self.energy_weight = {float(design['energy_weight'])!r}",
        "",
    ]
    for n in feats:
        f = by_name[n]
        expr = fast[n] if use_list else f.expr
        lines += [f"    def f_{_ident(n)}(self, s, o):",
                  f'        """{f.meaning} (scaled by 1/{f.scale:g})."""',
                  f"        return ({expr}) / {float(f.scale)!r}", ""]
    lines += ["    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):"]
    if use_list:
        lines += ["        s1, s2, s_o = s1.tolist(), s2.tolist(), s_o.tolist()"]
    lines += ["        g = self.gamma", "        comps = {}"]
    for t in used:
        key = _component_key(t)
        fn = f"self.f_{_ident(t['feature'])}"
        w = float(t["weight"])
        if t["kind"] == "potential":
            lines.append(f"        comps[{key!r}] = {w!r} * (g * {fn}(s2, s_o) - {fn}(s1, s_o))")
        else:
            lines.append(f"        comps[{key!r}] = {w!r} * {fn}(s2, s_o)")
    lines += [
        "        if victory_status == 'win':",
        "            comps['terminal'] = self.win_bonus",
        "        elif victory_status == 'loss':",
        "            comps['terminal'] = self.loss_penalty",
        "        else:",
        "            comps['terminal'] = 0.0",
        "        comps['game'] = self.game_weight * (float(reward_adv) - float(reward_opp))",
        "        # effort cost of a continuous action; a discrete action (an index, ndim 0) has none",
        "        a = a2.tolist() if a2.ndim > 0 else []",
        "        comps['energy'] = -self.energy_weight * sum(x * x for x in a)",
        "        total = 0.0",
        "        for v in comps.values():",
        "            total += v",
        "        return float(total), comps",
        "",
    ]
    notes = design.get("notes") or []
    header = [f"# {n}" for n in notes]
    return "\n".join(header + lines)


class OfflineBackend:
    """Feature-based reward writer + feedback-based evaluator; needs no model and makes no calls."""

    name = "offline"

    def check(self) -> None:
        return None

    def generate(self, request: GenerationRequest) -> LLMReply:
        feats = tuple(request.features)
        if not feats:
            raise ArcsError(f"the offline reward generator composes rewards from a game's features(), and game "
                            f"{request.game.title!r} names none: give the game features (a PettingZoo game: "
                            "features=[...] in its factory, see arcs.games.base.Feature), use an LLM backend "
                            "(--set search.llm=openai:MODEL), or a method without reward search (baseline1, baseline2)")
        dim = max(len(request.game.observation_fields) and request.game.observation_fields[-1].stop, 1)
        best_design = read_design(request.best.code) if request.best is not None and request.best.code else None
        seed = request.seed + 7919 * request.attempt
        if best_design is None:
            design = initial_design(feats, request.candidate, seed)
        else:
            assert request.best is not None  # best_design was read from it
            design = refine_design(best_design, request.best.feedback, feats, request.candidate, seed)
            design["notes"] = [f"round {request.round}, refined from {request.best.label}", *design["notes"]]
        code = write_code(design, feats, dim)
        return LLMReply(text=f"```python\n{code}```\n", model="offline", calls=0, meta={"design": design})

    def evaluate(self, request: EvaluationRequest) -> LLMReply:
        best, best_key = None, None
        keys = [score(c) for c in request.candidates]
        for i, key in enumerate(keys):
            if key is not None and (best_key is None or key > best_key):
                best, best_key = i, key
        why = ""
        if best_key is not None:
            tied = sum(1 for k in keys if k is not None and k[0] == best_key[0])
            if tied > 1:
                why = (f"{tied} candidates tie at the highest win rate over the last checkpoints "
                       f"({best_key[0]:.3f}); the tie is broken by the final game reward, highest here "
                       f"({best_key[1]:.3f})")
            else:
                why = (f"highest win rate over the last checkpoints ({best_key[0]:.3f}), "
                       f"final game reward {best_key[1]:.3f}")
        if best is None:
            text = '{"best": null, "reason": "no candidate finished training"}'
        else:
            text = json.dumps({"best": best, "reason": why})
        return LLMReply(text=text, model="offline", calls=0)


def score(c: CandidateView) -> tuple[float, float] | None:
    """(mean win rate over the last 3 checkpoints, final game reward); None for a failed candidate."""
    if c.error or not c.feedback:
        return None
    wins = [float(r.get("win_rate", 0.0)) for r in c.feedback[-3:]]
    return float(np.mean(wins)), float(c.feedback[-1].get("game_reward", 0.0))
