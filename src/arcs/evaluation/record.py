"""Record episodes of an attacker against its victim to a video (MP4) or an animated GIF."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from arcs.errors import ArcsError
from arcs.games.base import AttackerPolicy
from arcs.train.attacker_env import EnvSpec


def record(spec: EnvSpec, policy: AttackerPolicy, path: Path, episodes: int = 1, seed: int = 0,
           fps: int = 20, max_steps: int | None = None) -> dict[str, Any]:
    """Play ``episodes`` episodes (seeded ``seed``, ``seed+1``, ...) and write every frame to ``path``.

    The format follows the suffix: ``.mp4`` (needs imageio-ffmpeg) or ``.gif``.
    Returns the outcomes and the frame count.
    """
    import imageio.v2 as imageio

    path = Path(path)
    if path.suffix.lower() not in (".mp4", ".gif"):
        raise ArcsError(f"cannot record to {path.name}: use a .mp4 or .gif file name")
    env = spec.make()
    legend = getattr(env.game, "render_legend", None) or "attacker vs victim"
    victim = spec.victim or env.game.default_victim
    frames: list[Any] = []  # RGB frames (imageio's stubs want a list of its own array-like type)
    outcomes = []
    for ep in range(episodes):
        obs, _ = env.reset(seed=seed + ep)
        frame = env.render()
        if frame is None:
            raise ArcsError(f"game {spec.game} cannot render frames")
        frames.append(caption(frame, legend, f"episode {ep}  step 0   victim {victim}"))
        limit = max_steps or 10**9
        for t in range(limit):
            obs, _, done, _, info = env.step(policy(obs[None])[0])
            text = f"episode {ep}  step {t + 1}" + (f"  {info['outcome']}" if done else f"   victim {victim}")
            frames.append(caption(env.render(), legend, text))
            if done:
                outcomes.append({"episode": ep, "outcome": info["outcome"], "reason": info.get("reason", ""),
                                 "length": info["episode"]["l"]})
                break
    env.close()
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        if path.suffix.lower() == ".gif":
            imageio.mimsave(path, frames, duration=1000 / fps, loop=0)
        else:
            imageio.mimsave(path, frames, fps=fps, macro_block_size=1)
    except (ImportError, ValueError, RuntimeError) as exc:
        raise ArcsError(f"could not write {path}: {exc} (for MP4 install imageio-ffmpeg, or use .gif)") from None
    return {"path": str(path), "frames": len(frames), "episodes": outcomes}


def caption(frame: np.ndarray, legend: str, status: str) -> np.ndarray:
    """``frame`` with a strip below it: who is who (the game's colour key) and the episode's progress."""
    from PIL import Image, ImageDraw, ImageFont

    h, w = frame.shape[:2]
    strip = 30
    img = Image.new("RGB", (w, h + strip), (250, 250, 250))
    img.paste(Image.fromarray(np.ascontiguousarray(frame[..., :3]).astype(np.uint8)), (0, 0))
    draw = ImageDraw.Draw(img)
    font = ImageFont.load_default()
    for y, text, colour in ((h + 2, legend, (20, 20, 20)), (h + 15, status, (90, 90, 90))):
        while len(text) > 4 and draw.textlength(text, font=font) > w - 8:  # cut to the frame's width
            text = text[:-4] + "..."
        draw.text((4, y), text, fill=colour, font=font)
    return np.asarray(img)


def victim_as_attacker(spec_str: str, env_spec: EnvSpec, seed: int = 0) -> AttackerPolicy:
    """Drive the attacker's seat with any victim-type policy (e.g. a zoo agent, for zoo-vs-zoo videos)."""
    from arcs.victims import load_victim

    game = env_spec.make_game()
    player = load_victim(spec_str, game, seed=seed)
    player.reset(seed=seed)

    def act(obs: np.ndarray) -> np.ndarray:
        return np.stack([player.act(o) for o in obs])

    return act
