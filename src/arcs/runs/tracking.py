"""Weights & Biases tracking of a run (opt-in: ``arcs attack --track``).

The run's TensorBoard scalars (outcome rates, reward components, the mask's duals,
R_ft's diagnostics: everything arcs logs) are synced as they are written
(``sync_tensorboard``), the resolved config is the W&B config, and at the end the
report's PNG plots are logged as images.  W&B's own settings apply: ``WANDB_MODE=offline``
keeps everything on disk (``wandb sync`` uploads it later), ``WANDB_PROJECT`` and
``WANDB_ENTITY`` choose where it goes.  The W&B run's id, mode and folder are written to
the run folder's ``tracking.json``.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from arcs.errors import ArcsError
from arcs.runs.folder import RunFolder


@contextmanager
def tracking(enabled: bool, folder: RunFolder, config: dict[str, Any], project: str = "arcs") -> Iterator[Any]:
    """Track the block's run in W&B when ``enabled`` (yields the W&B run, or None)."""
    if not enabled:
        yield None
        return
    try:
        import wandb
    except ImportError:
        raise ArcsError("--track needs Weights & Biases: pip install 'arcs[track]'") from None
    run = wandb.init(project=os.environ.get("WANDB_PROJECT", project), name=folder.path.name, config=config,
                     dir=str(folder.path), sync_tensorboard=True, reinit=True)
    folder.write("tracking.json", {"service": "wandb", "id": run.id, "project": run.project,
                                   "mode": "offline" if run.settings._offline else "online",
                                   "dir": str(run.dir)})
    try:
        yield run
    finally:
        images = {f"plots/{p.relative_to(folder.path).with_suffix('')}": wandb.Image(str(p))
                  for p in sorted(folder.path.rglob("*.png")) if "wandb" not in p.parts}
        if images:
            run.log(images)
        run.finish()
