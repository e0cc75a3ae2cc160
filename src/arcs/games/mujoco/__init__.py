"""The MuJoCo competition games of Bansal et al. (2018): Sumo-Humans, You-Shall-Not-Pass, Kick-and-Defend.

Scenes are built in code (:mod:`arcs.games.mujoco.scene`); the pretrained
"agent zoo" victims are loaded by :mod:`arcs.victims.zoo`.
"""

import os as _os

if not _os.environ.get("DISPLAY"):  # headless: render offscreen through EGL unless told otherwise
    _os.environ.setdefault("MUJOCO_GL", "egl")
