"""The Language-Grasp checkpoint, read without Lightning.

`LanguageGraspModule` writes a Lightning checkpoint: `state_dict` (the model's weights, keys
`net.*`), `hyper_parameters` (its `__init__` arguments as plain values, `model` the
`ModelConfig` as a dict) and `CONFIDENCE_KEY` (the grounding confidence).  `load_module(ckpt)`
reads it safely (`torch.load(weights_only=True)`), builds the model from `model` with
`build_language_grasp` and returns a `QueryModel` in eval mode: what `answer`, evaluation and
the `Predictor` run.  `load_exported` (and `load_module` given a ``.safetensors`` file) builds
the same from an exported weights folder (`vlgrasp.core.exported`, written by
`python -m vlgrasp.weights`).
"""

from __future__ import annotations

from pathlib import Path

import torch

from vlgrasp.langgrasp.confidence import GroundingConfidence
from vlgrasp.langgrasp.model.config import build_language_grasp, normalize_config
from vlgrasp.langgrasp.query import QueryModel
from vlgrasp.langgrasp.text_cache import text_cache_for

CONFIDENCE_KEY = "grounding_confidence"  # the checkpoint entry LanguageGraspModule writes
# `LanguageGraspModule.__init__`'s arguments, the keys of `hyper_parameters` (a test holds the
# two equal); a checkpoint may lack the newer ones (their defaults apply), never add others.
HYPER_PARAMETERS = (
    "model", "attribute_epochs", "grounding_epochs", "grasp_epochs", "joint_epochs", "lr",
    "lr_text", "lr_backbone", "lr_decoder", "weight_decay", "warmup_steps", "loss_weights",
    "grasp_queries", "cache_text", "channels_last", "compile", "balanced_grasp_maps",
    "verifier_candidates", "prefill_text")


class CheckpointError(ValueError):
    """A checkpoint file is missing, unreadable or not a Language-Grasp checkpoint."""


def read_checkpoint(ckpt: str | Path, map_location: str = "cpu") -> dict:
    """The checkpoint's dict, checked to hold `state_dict` and `hyper_parameters.model` with no
    hyper-parameter this version does not know."""
    path = Path(ckpt)
    if not path.is_file():
        raise CheckpointError(f"{path}: checkpoint not found")
    try:
        state = torch.load(path, map_location=map_location, weights_only=True)
    except Exception as exc:  # unpickling errors of every kind: report, never execute
        raise CheckpointError(f"{path}: not a loadable checkpoint ({exc})") from None
    if not isinstance(state, dict) or "state_dict" not in state or \
            "hyper_parameters" not in state or "model" not in state["hyper_parameters"]:
        raise CheckpointError(f"{path}: not a Language-Grasp checkpoint "
                              "(no state_dict / hyper_parameters.model)")
    unknown = sorted(set(state["hyper_parameters"]) - set(HYPER_PARAMETERS))
    if unknown:
        raise CheckpointError(f"{path}: its hyper_parameters describe a model this version "
                              f"cannot build (unknown {unknown})")
    return state


def epochs_trained(ckpt: str | Path) -> int:
    """The fit loop's count of processed epochs when the checkpoint was written. A checkpoint
    saved at a training epoch's end (as the shipped configs save `last.ckpt`) counts that epoch
    (its `epoch` entry is still the epoch's index); one saved at validation end does not yet,
    so a plan of N epochs is complete exactly when this is N."""
    state = read_checkpoint(ckpt)
    try:
        return int(state["loops"]["fit_loop"]["epoch_progress"]["current"]["processed"])
    except (KeyError, TypeError):
        raise CheckpointError(f"{ckpt}: no fit-loop state (not written by a Lightning fit)") \
            from None


def load_module(ckpt: str | Path, map_location: str = "cpu", normalise: bool = True
                ) -> QueryModel:
    """The `QueryModel` of a checkpoint, weights loaded, in eval mode (the speed-ups and the
    text cache its hyper-parameters ask for, as in training; `normalise`: its sentences read
    into the generator's words, `QueryModel`).  A ``.safetensors`` file is the model of an
    exported weights folder (`load_exported`)."""
    path = Path(ckpt)
    if path.suffix == ".safetensors":
        return load_exported(path, normalise=normalise)
    state = read_checkpoint(path, map_location)
    module = _build_module(path, state["hyper_parameters"], state.get(CONFIDENCE_KEY),
                           normalise)
    missing, unexpected = module.load_state_dict(state["state_dict"], strict=False)
    if missing or unexpected:
        raise CheckpointError(f"{path}: weights do not fit the model it describes: "
                              f"missing {missing[:5]}, unexpected {unexpected[:5]}")
    return module.eval()


def load_exported(path: str | Path, verify: bool = True, normalise: bool = True
                  ) -> QueryModel:
    """The `QueryModel` of an exported weights folder's model file (`vlgrasp.core.exported`):
    its SHA-256 checked against the folder's record first (unless `verify` is False), the model
    built from the record's hyper-parameters with the frozen text encoder from its package —
    whose fingerprint must be the record's — and the stored tensors loaded as float32."""
    from vlgrasp.core.exported.tensors import read_verified, tensors_sha256

    path = Path(path)
    record, tensors = read_verified(path, verify)
    model = record["model"]
    module = _build_module(path, model["hyper_parameters"], model.get("confidence"), normalise)
    state = module.state_dict()
    frozen, text = sorted(set(state) - set(tensors)), model["frozen"]
    if len(frozen) != text["tensors"] or tensors_sha256(state, frozen) != text["sha256"]:
        raise CheckpointError(f"{path}: the installed {text['package']} text encoder is not "
                              f"the one these weights were trained with (version "
                              f"{text['version']}): install that version")
    unexpected = sorted(set(tensors) - set(state))
    if unexpected:
        raise CheckpointError(f"{path}: tensors the model does not have: {unexpected[:5]}")
    module.load_state_dict({**state, **{k: v.to(state[k].dtype) for k, v in tensors.items()}})
    return module.eval()


def _build_module(path: Path, hp: dict, confidence: dict | None, normalise: bool
                  ) -> QueryModel:
    """The untrained `QueryModel` that hyper-parameters `hp` describe (CheckpointError naming
    `path` when this version cannot build it)."""
    try:
        net = build_language_grasp(normalize_config(hp["model"] or {}))
    except (TypeError, ValueError) as exc:  # keys of another version, values out of range
        raise CheckpointError(f"{path}: its hyper_parameters describe a model this version "
                              f"cannot build ({exc})") from None
    net.speed_up(hp.get("channels_last", False), hp.get("compile", False))
    cache = text_cache_for(net.text_encoder, hp.get("cache_text", True))
    return QueryModel(net, cache, GroundingConfidence.from_dict(confidence),
                      normalise=normalise)
