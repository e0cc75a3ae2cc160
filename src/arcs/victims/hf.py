"""``hf:ORG/REPO``: a stable-baselines3 / sb3-contrib model from the Hugging Face Hub.

Spec: ``hf:ORG/REPO[@REVISION][?file=NAME.zip][&algo=NAME]``.  Repos in the
huggingface_sb3 / rl-baselines3-zoo layout hold ``<algo>-<env>.zip`` (named like the
repo, e.g. ``sb3/ppo-CartPole-v1`` holds ``ppo-CartPole-v1.zip``) and, optionally,
``config.yml``, ``args.yml`` and ``vec_normalize.pkl``.  The model zip is, in order:
``file=``, ``<REPO>.zip``, ``<algo>-<env>.zip`` from ``args.yml``, or the repo's only
``.zip``.  The files are fetched with ``huggingface_hub.snapshot_download`` (only those
named above) into the Hub cache (``HF_HOME`` / ``HF_HUB_CACHE``); with
``HF_HUB_OFFLINE=1``, or when the Hub cannot be reached, the cached copy is used.
Private and gated repos use the token of ``hf auth login`` / ``HF_TOKEN``.

Loading then follows the ``zoo3:`` rules (:func:`arcs.victims.zoo3.build_victim`):
algorithm from ``args.yml`` or the zip, normalisation as ``config.yml`` says (or,
without a config, whenever ``vec_normalize.pkl`` is present), ``frame_stack``, and
the space checks.  The zip and the statistics are pickles: load repos you trust.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import huggingface_hub  # a missing package is reported by the scheme loader: pip install 'arcs[hf]'
from huggingface_hub import constants as hf_constants
from huggingface_hub import errors as hf_errors

from arcs.errors import ArcsError
from arcs.victims.sb3 import SB3Victim, parse_options
from arcs.victims.zoo3 import VECNORM_NAMES, ZooRun, build_victim, read_zoo_yaml

OPTIONS = ("file", "algo")
SIDE_FILES = ("config.yml", "args.yml", *VECNORM_NAMES)
NOT_MODELS = ("train_eval_metrics.zip",)  # rl-zoo3 uploads its logs as a zip too
_REPO_ID = re.compile(r"[A-Za-z0-9][\w.-]*/[A-Za-z0-9][\w.-]*")


def _snapshot(repo_id: str, revision: str | None, patterns: list[str], spec: str) -> Path:
    """Fetch the files of ``repo_id`` matching ``patterns``; the local folder that holds them."""
    try:
        return Path(huggingface_hub.snapshot_download(
            repo_id=repo_id, revision=revision, allow_patterns=patterns, ignore_patterns=list(NOT_MODELS),
            local_files_only=bool(hf_constants.HF_HUB_OFFLINE)))
    except hf_errors.GatedRepoError:
        raise ArcsError(f"victim {spec}: {repo_id} is gated; accept its terms on huggingface.co and log in "
                        "(hf auth login, or set HF_TOKEN)") from None
    except hf_errors.RepositoryNotFoundError:
        raise ArcsError(f"victim {spec}: no Hugging Face model repo {repo_id} (or it is private: log in with "
                        "hf auth login, or set HF_TOKEN)") from None
    except hf_errors.RevisionNotFoundError:
        raise ArcsError(f"victim {spec}: {repo_id} has no revision {revision!r}") from None
    except hf_errors.LocalEntryNotFoundError:
        raise ArcsError(f"victim {spec}: cannot reach the Hugging Face Hub and {repo_id} is not in the local "
                        "cache (HF_HUB_CACHE); connect once to download it, or unset HF_HUB_OFFLINE") from None
    except (hf_errors.HfHubHTTPError, OSError, ValueError) as exc:
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ArcsError(f"victim {spec}: downloading {repo_id} failed: {msg}") from None


def _root_zips(folder: Path) -> list[Path]:
    if not folder.is_dir():
        return []
    return sorted(p for p in folder.glob("*.zip") if p.name not in NOT_MODELS and p.is_file())


def _pick_model(folder: Path, file: str | None, repo_name: str, spec: str) -> Path | None:
    """The model zip in a downloaded repo folder (``None``: not among the files fetched so far)."""
    if file is not None:
        path = folder / file
        if path.is_file():
            return path
        names = ", ".join(p.name for p in _root_zips(folder))
        raise ArcsError(f"victim {spec}: the repo has no file {file}" + (f"; its model zips: {names}" if names else ""))
    if (folder / f"{repo_name}.zip").is_file():
        return folder / f"{repo_name}.zip"
    args = read_zoo_yaml(folder / "args.yml") if (folder / "args.yml").is_file() else {}
    if args.get("algo") and args.get("env"):
        named = folder / f"{args['algo']}-{str(args['env']).replace('/', '-')}.zip"
        if named.is_file():
            return named
    zips = _root_zips(folder)
    if len(zips) > 1:
        raise ArcsError(f"victim {spec}: the repo holds several model zips ({', '.join(p.name for p in zips)}); "
                        f"pick one: {spec.partition('?')[0]}?file=NAME.zip")
    return zips[0] if zips else None


def load_hf_victim(arg: str, game: Any, stochastic: bool = False, seed: int | None = None) -> SB3Victim:
    """``hf:ORG/REPO[@REVISION][?file=NAME.zip][&algo=NAME]`` for ``game``."""
    spec = f"hf:{arg}"
    repo, opts = parse_options(arg, OPTIONS, "hf")
    repo_id, _, revision = repo.partition("@")
    if not _REPO_ID.fullmatch(repo_id):
        raise ArcsError(f"victim {spec!r} names no Hub repo; write hf:ORG/REPO, e.g. hf:sb3/ppo-CartPole-v1")
    repo_name = repo_id.split("/", 1)[1]
    file = opts.get("file")
    folder = _snapshot(repo_id, revision or None, [file or f"{repo_name}.zip", *SIDE_FILES], spec)
    model = _pick_model(folder, file, repo_name, spec)
    if model is None:  # not named like the repo: look at every zip at the top of the repo
        folder = _snapshot(repo_id, revision or None, ["*.zip", *SIDE_FILES], spec)
        model = _pick_model(folder, None, repo_name, spec)
    if model is None:
        raise ArcsError(f"victim {spec}: the repo holds no stable-baselines3 model zip")
    side = {n: folder / n for n in SIDE_FILES if (folder / n).is_file()}
    vecnorm = next((side[n] for n in VECNORM_NAMES if n in side), None)
    run = ZooRun(spec, model, side.get("config.yml"), side.get("args.yml"), vecnorm)
    algo, env = run.args.get("algo"), str(run.args.get("env", "")).replace("/", "-")
    run.args_name_the_model = file is None or file in (f"{repo_name}.zip", f"{algo}-{env}.zip")
    return build_victim(run, game, stochastic, seed, opts.get("algo"))
