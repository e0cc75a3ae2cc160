"""Recompute a CS run's validation of its first mask (``mask/`` as saved) against the pre-trained attacker.

Cells whose fine-tuning ran before the fix "Re-fits train a copy of the initial mask" validated
a mask that the re-fits had already trained further; this rewrites ``perturbation_validation_pre``
and the ``mask`` summary from the files on disk, marks ``pre_validation_recomputed`` and rewrites
the report.  Usage: ``python scripts/recompute_first_mask_validation.py RUN_DIR...``
"""
import sys
from pathlib import Path

from arcs.config import AttackConfig
from arcs.critical.perturbation import validate_perturbation
from arcs.methods.cs.phases import AttackerFiles, CSRun, _load_mask
from arcs.methods.registry import METHODS
from arcs.reports.cs_report import write_report
from arcs.runs.folder import RunFolder

for d in sys.argv[1:]:
    folder = RunFolder(Path(d))
    summary = folder.read("eval.json")
    if summary.get("pre_validation_recomputed"):
        continue
    cfg = AttackConfig.from_dict(folder.config())
    settings = METHODS.get(cfg.method).settings(cfg)
    run = CSRun.create(cfg, settings, folder, False, summary["reward"], "AR" if cfg.method == "arcs" else
                       {"baseline1cs": "Baseline1", "baseline2cs": "Baseline2"}[cfg.method])
    mask = _load_mask(folder.path / "mask", "mask")
    att = run.attacker(AttackerFiles.of(RunFolder(folder.path / "pre")))
    summary["perturbation_validation_pre"] = validate_perturbation(run.spec, att, mask.policy, settings.validation_episodes,
                                                      seed=cfg.eval_seed)
    summary["mask"] = mask.summary()
    summary["pre_validation_recomputed"] = True
    folder.write("eval.json", summary)
    write_report(folder, summary, run.label)
    t = summary["perturbation_validation_pre"]
    print(d, {k: t[k]["victim_failure_rate"]["value"] for k in ("none", "random", "critical")}, t["critical_beats_random"])
