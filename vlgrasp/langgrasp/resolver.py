"""The ``neural`` resolver of the registry (`vlgrasp.resolvers`): a Language-Grasp checkpoint
through `vlgrasp.langgrasp.predictor.load_predictor`.

Its referring box is mapped to the world object whose box overlaps it most (IoU,
`box_to_object`); its `confidence` is the model's own trust in the box
(`vlgrasp.langgrasp.confidence`), not the box's overlap with the chosen object: the box
head's calibrated peak, the known-word share and, where the checkpoint has a token attribute
head with the catalogue's categories, whether the answered place shows the type the sentence
names (`confidence.AnswerTypes`) — all of it `Predictor.predict`'s, so the resolver
and `vlgrasp predict` give one confidence and refusal.  An unconfident answer with a known
reason is a refusal (the package's convention: `object_ids` [], `confident` false, `refusal`
a sentence for people).  The sentence reaches the model in the generator's words
(`vlgrasp.langgrasp.normalise`, in the query path); the answer keeps `lexicon` (the rewritten
words' paths), `model_sentence` and `unknown` (words nothing knows: "I do not know
'blicket'").
"""

from __future__ import annotations

import time

import numpy as np

from vlgrasp.core.geometry import box_iou, xywh_to_xyxy
from vlgrasp.core.grounding import Observation, Resolver
from vlgrasp.core.world import World
from vlgrasp.dcg.core.scene import build_scene


def neural_resolver(checkpoint: str | None = None, presence: bool = True,
                    normalise: bool = True) -> Resolver:
    """Answer from a checkpoint: predicted box → the world object of highest IoU.
    `presence` False leaves the type-presence factor out of the confidence (the answers of
    before it existed, for comparison); `normalise` False gives the model the sentences as
    typed (`vlgrasp.langgrasp.normalise`)."""
    if not checkpoint:
        raise ValueError("the neural resolver needs a model checkpoint (--checkpoint)")
    try:
        from vlgrasp.langgrasp.predictor import load_predictor
    except ImportError as e:
        raise ValueError(f"the neural resolver needs vlgrasp.langgrasp.predictor ({e})") from None
    predictor = load_predictor(checkpoint, presence=presence, normalise=normalise)

    def resolve(utterance: str, observation: Observation) -> dict:
        if observation.rgb is None or observation.depth is None:
            raise ValueError("the neural resolver needs the observation's RGB and depth images")
        t0 = time.perf_counter()
        pred = predictor.predict(observation.rgb, observation.depth, utterance)
        out = box_to_object(observation.world, pred["box"])
        # The model's own trust in its box (not the box's overlap with the chosen object).
        out.update(confidence=pred["confidence"], confident=pred["confident"],
                   unknown_words=pred["unknown_words"])
        for key in ("named_type", "type_presence", "lexicon", "unknown", "model_sentence"):
            if key in pred:
                out[key] = pred[key]
        if "refusal" in pred:
            out.update(object_ids=[], kind=None, refusal=pred["refusal"])
        out["ms"] = round((time.perf_counter() - t0) * 1000.0, 3)
        return out

    return resolve


def box_to_object(world: World, box_xywh) -> dict:
    """The grounding of a referring box: the object whose bbox has the highest IoU with it."""
    boxed = [o for o in world.objects if o.bbox is not None]
    result = {"object_ids": [], "kind": None, "confidence": 0.0, "action": "none",
              "box": [float(v) for v in box_xywh], "iou": 0.0, "phrases": []}
    if not boxed:
        return result
    ious = box_iou(xywh_to_xyxy(np.asarray([box_xywh], dtype=float)),
                   xywh_to_xyxy(np.asarray([o.bbox for o in boxed], dtype=float)))[0]
    best = int(np.argmax(ious))
    if ious[best] <= 0.0:
        return result
    obj = boxed[best]
    result.update(object_ids=[obj.id], kind=build_scene(world).by_id[obj.id].kind,
                  confidence=round(float(ious[best]), 4), iou=round(float(ious[best]), 4))
    return result
