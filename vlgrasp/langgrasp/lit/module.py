"""Lightning training of Language-Grasp in its paper's two stages (§3.3), an optional visual
pre-training stage before them and an optional joint stage after.

The first `attribute_epochs` (ours, 0 = off) train the visual branch and the token attribute
head alone, on dense per-token labels of every object and with the image turned and mirrored at
random: our stand-in for the COCO detection pre-training that the paper's DETR branch starts from.
The next `grounding_epochs` train the grounding (text projection, visual branch, fusion, box
head, and the box refiner when there is one) with L1 + GIoU; the next `grasp_epochs` train
the grasp decoder alone on ground-truth boxes with the heatmap MSE (and the grasp verifier, when
there is one, on candidate grasps around those objects); `joint_epochs` then train
everything with both losses.  The schedule is a table, `vlgrasp.langgrasp.lit.stages.STAGES`, that
`training_step` runs and that sets the trainer's `max_epochs`; the targets come from
`vlgrasp.langgrasp.lit.targets`.  The forward pieces are the model's (`LanguageGrasp.ground`,
`grasp`, `classify_tokens`), and validation runs the query path that prediction runs
(`vlgrasp.langgrasp.query`), so nothing here is needed to predict.  AdamW with lower learning
rates for the pretrained parts (BERT, and a pretrained backbone), linear warm-up and a cosine
decay restarted at each stage, gradient clipping from the Trainer.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict

import lightning as L
import numpy as np
import torch

from vlgrasp.core.distributed import all_reduce_sums, is_distributed
from vlgrasp.data.dihedral import random_dihedral
from vlgrasp.data.mirror import mirror_sentence
from vlgrasp.langgrasp.checkpoint import CONFIDENCE_KEY
from vlgrasp.langgrasp.confidence import Calibrator, GroundingConfidence, vocabulary_of
from vlgrasp.langgrasp.evaluate.metrics import GraspMeter, GroundingMeter
from vlgrasp.langgrasp.lit import targets
from vlgrasp.langgrasp.lit.criterion import DEFAULT_WEIGHTS, LanguageGraspCriterion
from vlgrasp.langgrasp.lit.stages import StageSchedule
from vlgrasp.langgrasp.model.config import ModelConfig, build_language_grasp, normalize_config
from vlgrasp.langgrasp.postprocess import (
    BoxPostProcessor,
    GraspPostProcessor,
    VerifierPostProcessor,
)
from vlgrasp.langgrasp.query import evaluate_batch, object_rows
from vlgrasp.langgrasp.text_cache import text_cache_for


class LanguageGraspModule(L.LightningModule):
    """Trains and validates `LanguageGrasp`.

    Args:
        model: the model's configuration (parts, widths, depths, BERT path).
        attribute_epochs / grounding_epochs / grasp_epochs / joint_epochs: length of each
            stage (`attribute_epochs` needs `model.attributes`).
        lr: learning rate of the parts trained from scratch.
        lr_text: learning rate of BERT (its top `model.text.train_layers` layers when
            `model.text.freeze`; unused when nothing of it trains).
        lr_backbone: learning rate of the CNN backbone (lower for a pretrained one).
        lr_decoder: learning rate of the grasp decoder and verifier (None: `lr`).
        weight_decay: AdamW weight decay.
        warmup_steps: linear warm-up at the start of each stage.
        loss_weights: λ of each loss term (`loss_l1`, `loss_giou`, `loss_quality`,
            `loss_angle`, `loss_width`); defaults λ1 = 5, λ2 = 2, grasp terms 1.
        grasp_queries: at most this many queries per batch train the decoder.
        verifier_candidates: candidate grasps per object that train the grasp verifier
            (`model.verifier`) in each step of the grasp stage.
        balanced_grasp_maps: heatmap losses balanced between grasp and background pixels
            (see `LanguageGraspCriterion`); off = the paper's whole-map MSE.
        cache_text: keep frozen-BERT features per sentence (a frozen text branch only).
        prefill_text: with `cache_text`, compute every training sentence's features when the
            fit starts (`prefill_text_cache`) rather than as the steps meet them.
        channels_last: the CNN backbone's weights and the images in channels-last memory
            order (faster convolutions on GPU tensor cores, with `trainer.precision:
            bf16-mixed`); the state dict is unchanged.
        compile: `torch.compile` the visual encoder and the fusion in place (same state dict
            keys); the first steps pay for compilation.  Off by default.
    """

    def __init__(self, model: ModelConfig | None = None, attribute_epochs: int = 0,
                 grounding_epochs: int = 10,
                 grasp_epochs: int = 3, joint_epochs: int = 0, lr: float = 2e-4,
                 lr_text: float = 1e-5, lr_backbone: float = 2e-4,
                 lr_decoder: float | None = None, weight_decay: float = 1e-4,
                 warmup_steps: int = 100, loss_weights: dict[str, float] | None = None,
                 grasp_queries: int = 32, cache_text: bool = True, channels_last: bool = False,
                 compile: bool = False, balanced_grasp_maps: bool = False,
                 verifier_candidates: int = 32, prefill_text: bool = True):
        super().__init__()
        cfg = normalize_config(model or ModelConfig())
        if attribute_epochs and not cfg.attributes:
            raise ValueError("attribute_epochs > 0 trains the token attribute head: set "
                             "model.attributes (e.g. {category: 12, color: 8, size: 2})")
        if cfg.verifier is not None and "loss_verify" not in (loss_weights or DEFAULT_WEIGHTS):
            raise ValueError("model.verifier trains with loss_verify (and loss_verify_width): "
                             "give them weights in loss_weights")
        if verifier_candidates < 1:
            raise ValueError(f"verifier_candidates must be >= 1, got {verifier_candidates}")
        if attribute_epochs and "loss_attributes" not in (loss_weights or DEFAULT_WEIGHTS):
            raise ValueError("attribute_epochs > 0 trains with loss_attributes: give it a weight "
                             "in loss_weights")
        # Plain values only, so checkpoints load with torch.load(weights_only=True).
        self.save_hyperparameters({
            "model": asdict(cfg), "attribute_epochs": attribute_epochs,
            "grounding_epochs": grounding_epochs,
            "grasp_epochs": grasp_epochs, "joint_epochs": joint_epochs, "lr": lr,
            "lr_text": lr_text, "lr_backbone": lr_backbone, "lr_decoder": lr_decoder,
            "weight_decay": weight_decay,
            "warmup_steps": warmup_steps, "loss_weights": dict(loss_weights or DEFAULT_WEIGHTS),
            "grasp_queries": grasp_queries, "cache_text": cache_text,
            "channels_last": channels_last, "compile": compile,
            "balanced_grasp_maps": balanced_grasp_maps,
            "verifier_candidates": verifier_candidates, "prefill_text": prefill_text})
        self.net = build_language_grasp(cfg)
        self.net.speed_up(channels_last, compile)
        self.criterion = LanguageGraspCriterion(self.hparams.loss_weights,
                                                balanced_grasp_maps)
        self.text_cache = text_cache_for(self.net.text_encoder, cache_text)
        self.box_post = BoxPostProcessor()
        self.grasp_post = GraspPostProcessor()
        self.verify_post = VerifierPostProcessor(self.net.grasp_verifier)
        self.confidence = GroundingConfidence()
        self._meters: dict[str, object] = {}

    def train(self, mode: bool = True):
        """Train mode everywhere but a frozen BERT, which stays in eval (no dropout), so its
        cached features are the features it would compute."""
        super().train(mode)
        if self.net.text_encoder.frozen:
            self.net.text_encoder.bert.eval()
        return self

    # -- stages ------------------------------------------------------------------------------
    @property
    def schedule(self) -> StageSchedule:
        """The stages' epochs (`vlgrasp.langgrasp.lit.stages`), from the hyper-parameters."""
        return StageSchedule(self.hparams)

    def stage_of(self, epoch: int) -> str:
        return self.schedule.stage_of(epoch).name

    # -- the model's forward pieces, on a collated batch ---------------------------------------
    def ground(self, batch: dict, need_attention: bool = False) -> dict:
        """`LanguageGrasp.ground` on a collated batch (`images`, `sentences`, `image_index`,
        `depth` and, in training, the true `boxes` the refiner trains from, moved by a
        generator seeded with the global step), with this module's text cache."""
        generator = true_boxes = None
        if self.training and self.net.box_refiner is not None:
            generator = torch.Generator().manual_seed(int(self.global_step))
            true_boxes = batch["boxes"]
        return self.net.ground(batch["images"], batch["sentences"], batch["image_index"],
                               batch.get("depth"), need_attention, self.text_cache,
                               true_boxes, generator)

    def grasp_targets(self, batch: dict, keep: list[int]) -> dict:
        """The decoder's target maps of the queries `keep` (`vlgrasp.langgrasp.lit.targets`)."""
        return targets.grasp_targets(batch, keep, self.device)

    def verifier_step(self, batch: dict, rows: list[int],
                      rng: np.random.Generator | None = None) -> tuple[dict, dict]:
        """Outputs and targets of the grasp verifier on `verifier_candidates` candidate
        grasps around the object of each query in `rows` (`vlgrasp.data.grasp.candidates`;
        drawn from `rng`, by default a generator seeded with the global step)."""
        if rng is None:
            rng = np.random.default_rng(int(self.global_step))
        c = targets.verifier_candidates(batch, rows, self.hparams.verifier_candidates, rng)
        owner = c["owner"]
        dev = self.device
        out = self.net.grasp_verifier(batch["depth"], batch["image_index"][owner].to(dev),
                                      batch["boxes"][owner].to(dev), c["centres"].to(dev),
                                      c["theta"].to(dev))
        labels = {"verify_valid": c["valid"].to(dev),
                  "verify_width_frac": c["width"].to(dev) / out["side"]}
        return {"verify_logit": out["logit"], "verify_width_frac": out["width_frac"]}, labels

    def token_labels(self, batch: dict, grid: tuple[int, int]) -> torch.Tensor | None:
        """(B, 3, Hz·Wz) labels of the attribute head from the batch's `objects`; None when
        the head is off or the layout has no object table."""
        head = self.net.attribute_head
        if head is None:
            return None
        num_categories = head.heads["category"].out_features - 1  # the last is background
        return targets.token_labels(batch, grid, num_categories, self.device)

    def attribute_step(self, batch: dict, generator: torch.Generator | None = None
                       ) -> tuple[dict, dict]:
        """Outputs and targets of the visual pre-training stage: the visual branch and the
        attribute head on the batch's images, turned and mirrored at random with their token
        labels (`vlgrasp.data.dihedral`; drawn from `generator`, by default one seeded with
        the global step); no sentence, no fusion."""
        images = batch["images"]
        grid = self.net.token_grid(*images.shape[-2:])
        labels = self.token_labels(batch, grid)
        if labels is None:
            raise ValueError("the attributes stage needs a layout with an object table "
                             "(the synthetic or a refer layout)")
        if generator is None:
            generator = torch.Generator().manual_seed(int(self.global_step))
        images, labels = random_dihedral(images, labels.unflatten(-1, grid), generator)
        outputs = self.net.classify_tokens(images.contiguous())  # attr_* (B, N, classes)
        outputs.pop("grid")
        return outputs, {"token_labels": labels.flatten(-2).contiguous()}

    def _grasp_rows(self, batch: dict) -> list[int]:
        """The queries whose grasps train the decoder: one per referred object with grasp
        labels (the decoder sees the depth and the box region, not the sentence, so two
        sentences about one object would be the same sample twice), at most `grasp_queries`."""
        rows = [i for i in object_rows(batch)[0] if len(batch["grasps"][i])]
        if len(rows) > self.hparams.grasp_queries:
            rows = sorted(np.random.default_rng(self.global_step).choice(
                rows, self.hparams.grasp_queries, replace=False).tolist())
        return rows

    # -- training ----------------------------------------------------------------------------
    def training_step(self, batch: dict, batch_idx: int):
        """The steps of the current epoch's stage (`vlgrasp.langgrasp.lit.stages.STAGES`),
        summed."""
        index = self.schedule.index_of(self.current_epoch)
        stage = self.schedule.stage_of(self.current_epoch)
        outputs, labels = {}, {}
        for step in stage.steps:
            out, lab = getattr(self, f"_{step}_outputs")(batch)
            outputs.update(out)
            labels.update(lab)
        if not labels or (stage.needs_grasps and "quality" not in labels):
            return self._nothing_to_learn()  # no grasp labels in this batch
        losses = self.criterion(outputs, labels)
        n = len(batch["sentences"])
        self.log_dict({f"train/{k}": v for k, v in losses.items() if k != "loss"},
                      batch_size=n)
        self.log("train/loss", losses["loss"], prog_bar=True, batch_size=n)
        self.log("stage", float(index), prog_bar=True, batch_size=n)
        return losses["loss"]

    def _attributes_outputs(self, batch: dict) -> tuple[dict, dict]:
        return self.attribute_step(batch)

    def _ground_outputs(self, batch: dict) -> tuple[dict, dict]:
        """Grounding outputs; targets: the true boxes and, with an object table, token labels."""
        outputs = self.ground(batch)
        labels = {"boxes": batch["boxes"]}
        tokens = self.token_labels(batch, outputs["grid"])
        if tokens is not None:
            labels["token_labels"] = tokens
        return outputs, labels

    def _grasp_outputs(self, batch: dict) -> tuple[dict, dict]:
        """The decoder's maps in the true boxes of `_grasp_rows` (and the verifier's outputs
        on candidates around them); nothing without depth or grasp labels."""
        if batch["depth"] is None:
            return {}, {}
        rows = self._grasp_rows(batch)
        if not rows:
            return {}, {}
        idx = batch["image_index"][rows]
        outputs = self.net.grasp(batch["depth"][idx], batch["boxes"][rows])
        labels = self.grasp_targets(batch, rows)
        if self.net.grasp_verifier is not None:
            v_out, v_labels = self.verifier_step(batch, rows)
            outputs.update(v_out)
            labels.update(v_labels)
        return outputs, labels

    def _nothing_to_learn(self):
        """None skips the step in one process; under DDP the other ranks would wait for this
        one's gradients forever, so it sends zeros instead (a zero loss over every weight)."""
        if not is_distributed():
            return None
        return sum(p.sum() for p in self.parameters() if p.requires_grad) * 0.0

    # -- validation --------------------------------------------------------------------------
    def on_validation_epoch_start(self) -> None:
        self._meters = {"grounding": GroundingMeter(), "grasp": GraspMeter(),
                        "refgrasp": GraspMeter(), "category": {"hits": 0, "n": 0}}
        self._calibrator = Calibrator()

    def evaluate_batch(self, batch: dict, grasps: bool = True,
                       need_attention: bool = False) -> dict:
        """Predicted boxes `box_xywh` (Q, 4) px, their `peak_mass` (Q,), the grounding
        outputs `out` and, with depth and `grasps`, grasps (lists of (N, 6)) in the true box
        (`grasps_gt_box`) and in the predicted box (`grasps_pred_box`): the query path on the
        sentences and on the true boxes (`vlgrasp.langgrasp.query.evaluate_batch`)."""
        return evaluate_batch(self, batch, grasps, need_attention)

    @torch.no_grad()
    def category_hits(self, batch: dict) -> tuple[int, int]:
        """(right, total) category predictions of the attribute head on the object tokens."""
        if self.net.attribute_head is None:
            return 0, 0
        out = self.net.classify_tokens(batch["images"])
        labels = self.token_labels(batch, out["grid"])
        if labels is None:
            return 0, 0
        logits = out["attr_category"]  # (B, N, C)
        target = labels[:, 0]  # (B, N)
        objects = (target != logits.shape[-1] - 1) & (target >= 0)
        return int((logits.argmax(-1)[objects] == target[objects]).sum()), int(objects.sum())

    def validation_step(self, batch: dict, batch_idx: int) -> None:
        stage = self.stage_of(self.current_epoch)
        if stage == "attributes":  # no sentence has been learnt yet: score the tokens only
            hits, n = self.category_hits(batch)
            self._meters["category"]["hits"] += hits
            self._meters["category"]["n"] += n
            return
        # The decoder is untrained during the grounding stage: its maps are not worth scoring.
        trained = self.schedule.grasps_trained(self.current_epoch)
        res = self.evaluate_batch(batch, grasps=trained)
        self._meters["grounding"].update(res["box_xywh"].cpu().numpy(),
                                         batch["box_xywh"].numpy())
        self._calibrator.update(res["peak_mass"], res["box_xywh"].cpu().numpy(),
                                batch["box_xywh"].numpy())
        if "grasps_gt_box" in res:
            for i, gts in enumerate(batch["grasps"]):
                if len(gts):
                    self._meters["grasp"].update(res["grasps_gt_box"][i].cpu().numpy(), gts)
                    self._meters["refgrasp"].update(res["grasps_pred_box"][i].cpu().numpy(),
                                                    gts)

    def on_validation_epoch_end(self) -> None:
        # Raw counts summed over ranks under DDP (not a mean of per-rank ratios), so every
        # rank logs the whole split's metric and no further sync is needed.
        # Every rank is in the same stage, so each takes the same collectives.
        category = self._meters.pop("category")
        if self.stage_of(self.current_epoch) == "attributes":
            category = all_reduce_sums(category)
            acc = category["hits"] / max(category["n"], 1)
            self.log_dict({"val/category_acc": acc, "val/score": 0.0}, prog_bar=True)
            return
        meters = {k: m.synced() for k, m in self._meters.items()}
        g = meters["grounding"].compute()
        values = {"val/acc": g["acc"], "val/miou": g["miou"]}
        if meters["grasp"].compute()["n"]:
            values["val/j1"] = meters["grasp"].compute()["j1"]
            values["val/refgrasp"] = meters["refgrasp"].compute()["j1"]
        values = {k: float(np.nan_to_num(v)) for k, v in values.items()}
        values["val/score"] = values["val/acc"] + values.get("val/refgrasp", 0.0)
        self.log_dict(values, prog_bar=True, sync_dist=False)
        platt = self._calibrator.fit()
        if platt is not None and not self.trainer.sanity_checking:
            self.confidence.platt = platt  # this rank's share of the split under DDP

    # -- grounding confidence (vlgrasp.langgrasp.confidence) ----------------------------------
    def on_fit_start(self) -> None:
        """The training sentences' vocabulary, for the confidence's known-word share, and
        their frozen-BERT features cached up front (`prefill_text_cache`)."""
        dm = self.trainer.datamodule
        if dm is not None and hasattr(dm, "split"):
            data = dm.split(dm.hparams.train_split)
            sentences = [q["sentence"] for group in data.groups for q in group]
            self.confidence.vocabulary = frozenset(vocabulary_of(sentences))
            if self.text_cache is not None and self.hparams.prefill_text \
                    and self.schedule.runs("ground"):
                self.prefill_text_cache(sentences, dm.hparams.get("mirror_prob", 0.0) > 0,
                                        getattr(dm, "sentence_variants", None))

    def prefill_text_cache(self, sentences: list[str], mirrored: bool,
                           variants=None) -> None:
        """BERT's features of every training sentence (and, with mirror augmentation, of its
        mirror image; with `variants`, a function of the sentences, of what the data's lexicon
        swap may write for them) computed once, in batches of similar lengths, at the trainer's
        precision: left to the steps, a step meeting new sentences runs BERT on them one
        small batch at a time, and sampling a few sentences per image per epoch meets new
        ones in every epoch.  Sentences that augmentation rewrites are still cached as met."""
        if mirrored:
            sentences = sentences + [mirror_sentence(s) for s in sentences]
        if variants is not None:
            sentences = sentences + variants(sentences)
        start, before = time.perf_counter(), len(self.text_cache.store)
        with self.trainer.precision_plugin.forward_context():
            self.text_cache.fill(self.net.text_encoder, sentences, self.device)
        if self.trainer.is_global_zero:
            print(f"[vlgrasp] text features of {len(self.text_cache.store) - before} training "
                  f"sentences cached in {time.perf_counter() - start:.1f} s", flush=True)

    def on_save_checkpoint(self, checkpoint: dict) -> None:
        checkpoint[CONFIDENCE_KEY] = self.confidence.to_dict()

    def on_load_checkpoint(self, checkpoint: dict) -> None:
        self.confidence = GroundingConfidence.from_dict(checkpoint.get(CONFIDENCE_KEY))

    # -- optimisation ------------------------------------------------------------------------
    def param_groups(self) -> list[dict]:
        h = self.hparams
        bert = [p for p in self.net.text_encoder.bert.parameters() if p.requires_grad]
        backbone = [p for p in self.net.visual_encoder.backbone.parameters() if p.requires_grad]
        grasp_parts = [self.net.grasp_decoder, self.net.grasp_verifier]
        decoder = ([p for part in grasp_parts if part is not None
                    for p in part.parameters() if p.requires_grad]
                   if h.get("lr_decoder") is not None else [])
        taken = {id(p) for p in bert + backbone + decoder}
        rest = [p for p in self.parameters() if p.requires_grad and id(p) not in taken]
        groups = [{"params": rest, "lr": h.lr}, {"params": backbone, "lr": h.lr_backbone}]
        if decoder:
            groups.append({"params": decoder, "lr": h.lr_decoder})
        if bert and h.lr_text > 0:
            groups.append({"params": bert, "lr": h.lr_text})
        return [g for g in groups if g["params"]]

    def lr_factor(self, step: int) -> float:
        """Warm-up then cosine to 5 %, restarted at each stage's first step."""
        n = self.trainer.num_training_batches  # inf until the train loader exists
        per_epoch = max(int(n), 1) if math.isfinite(n) else 1
        first, last = self.schedule.bounds(step // per_epoch)
        local = step - first * per_epoch
        total = max((last - first) * per_epoch, 1)
        warm = min(1.0, (local + 1) / max(self.hparams.warmup_steps, 1))
        return warm * (0.05 + 0.95 * 0.5 * (1 + math.cos(math.pi * min(local / total, 1.0))))

    def configure_optimizers(self):
        opt = torch.optim.AdamW(self.param_groups(), weight_decay=self.hparams.weight_decay)
        sched = torch.optim.lr_scheduler.LambdaLR(opt, self.lr_factor)
        return {"optimizer": opt, "lr_scheduler": {"scheduler": sched, "interval": "step"}}
