"""Language-Grasp's evaluation protocols on a trained module: grounding, grasp, referring grasp.

* grounding — accuracy (IoU ≥ 0.5 with the true box; the comparison is an option) and mean IoU
  over every (ref, sentence) of a RefCOCO-layout split;
* grasp — the rectangle metric's J@1 / J@5 of the decoder given the *true* box of each referred
  object (the paper's decoder analysis), or on a Jacquard / Cornell layout with the whole image
  as region (label-free: nothing of the labels is used at test time);
* refgrasp — the grasp predicted inside the *predicted* box, judged against the referred
  object's rectangles only (J@1 is the accuracy).

Each function returns a metrics dict and, with `pictures`, the samples to draw.
"""

from __future__ import annotations

import time

import torch

from vlgrasp.data.datamodules import QueryCollator, SceneQueryDataset
from vlgrasp.data.synthetic.expressions import STRATEGIES, WORD_GROUPS, expression_groups
from vlgrasp.langgrasp.evaluate.metrics import GraspMeter, GroundingMeter


def _batches(dataset, batch_images: int, max_images: int | None = None):
    collate = QueryCollator(None)
    n = len(dataset) if max_images is None else min(max_images, len(dataset))
    for start in range(0, n, batch_images):
        yield collate([dataset[i] for i in range(start, min(start + batch_images, n))])


@torch.no_grad()
def evaluate_refer(module, data_root, dataset: str, split_by: str, split: str,
                   batch_images: int = 8, pictures: int = 0, bf16: bool = False,
                   iou_threshold: float = 0.5, strict: bool = False,
                   data_options: dict | None = None,
                   max_images: int | None = None) -> tuple[dict, list]:
    """Grounding, decoder (true box) and referring-grasp metrics on one split.

    `data_options` are further `SceneQueryDataset` arguments (`source`, `index_root`,
    `image_root`, `cache_images`). Returns (metrics, picture samples): metrics has
    `grounding` {acc, miou, n}, `grasp` {j1, j5, n} and `refgrasp` {acc, j5, n} (the last
    two only with depth and grasp labels), `by_category` {name: the same three} over the
    queries of each referred object category, where the layout names them, and for the
    synthetic dataset `by_expression` {group: the same three} over the sentences of each
    group of `vlgrasp.data.synthetic.expressions.expression_groups` (a sentence is in its
    strategy's group and in each word group it uses, so these groups overlap).
    """
    ds = SceneQueryDataset(data_root, dataset, split_by, split, **(data_options or {}))
    grouped = dataset == "synthetic"  # other datasets' sentences are not the grammar's

    def new_meters() -> dict:
        return {"grounding": GroundingMeter(iou_threshold, strict), "grasp": GraspMeter(),
                "refgrasp": GraspMeter()}

    meters = new_meters()
    by_category: dict[str, dict] = {}  # the same meters for each referred category
    by_expression: dict[str, dict] = {}  # ... and for each expression group
    samples: list[dict] = []
    start = time.perf_counter()
    n_queries = 0
    for batch in _batches(ds, batch_images, max_images):
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
            res = module.evaluate_batch(batch, grasps=True, need_attention=pictures > 0)
        pred, gt = res["box_xywh"].cpu().numpy(), batch["box_xywh"].numpy()
        n_queries += len(pred)
        for i, gts in enumerate(batch["grasps"]):
            category = batch["categories"][i]
            groups = [meters] if category is None else \
                [meters, by_category.setdefault(str(category), new_meters())]
            if grouped:
                groups += [by_expression.setdefault(g, new_meters())
                           for g in expression_groups(batch["sentences"][i])]
            graded = "grasps_gt_box" in res and len(gts)
            if graded:  # converted once, scored into every group the query belongs to
                in_gt_box = res["grasps_gt_box"][i].cpu().numpy()
                in_pred_box = res["grasps_pred_box"][i].cpu().numpy()
            for m in groups:
                m["grounding"].update(pred[i], gt[i])
                if graded:
                    m["grasp"].update(in_gt_box, gts)
                    m["refgrasp"].update(in_pred_box, gts)
            if len(samples) < pictures:
                samples.append(_picture_sample(batch, res, i))
    seconds = time.perf_counter() - start
    metrics = {**_summarise(meters),
               "ms_per_query": round(1000.0 * seconds / max(n_queries, 1), 2)}
    if by_category:
        metrics["by_category"] = {c: _summarise(m) for c, m in sorted(by_category.items())}
    if by_expression:
        metrics["by_expression"] = {g: _summarise(by_expression[g])
                                    for g in STRATEGIES + WORD_GROUPS if g in by_expression}
    metrics["inpainted_depth_pixels"] = ds.inpainted
    return metrics, samples


def _summarise(meters: dict) -> dict:
    """`grounding` {acc, miou, n} and, when any query had grasp labels, `grasp` {j1, j5, n}
    and `refgrasp` {acc, j5, n} of one set of `evaluate_refer` meters."""
    out = {"grounding": meters["grounding"].compute()}
    if meters["grasp"].compute()["n"]:
        out["grasp"] = meters["grasp"].compute()
        r = meters["refgrasp"].compute()
        out["refgrasp"] = {"acc": r["j1"], "j5": r["j5"], "n": r["n"]}
    return out


def _picture_sample(batch: dict, res: dict, i: int) -> dict:
    """What `vlgrasp.langgrasp.evaluate.pictures` needs to redraw query `i` of a batch."""
    b = int(batch["image_index"][i])
    return {"image_path": batch["image_paths"][b], "depth_path": batch["depth_paths"][b],
            "sentence": batch["sentences"][i], "true_box": batch["box_xywh"][i].numpy(),
            "true_grasps": batch["grasps"][i], "pred_box": res["box_xywh"][i].cpu().numpy()}


def evaluate_grasp_images(module, dataset, size: int = 224, bf16: bool = False,
                          **thresholds) -> dict:
    """Label-free J@1 / J@5 on a Jacquard or Cornell dataset object (`load_sample(i)` gives
    `depth`, `grasps`): the image is resized to `size`², the region is the whole image, and
    predicted rectangles are mapped back to the original pixels. The other input modes, test
    folds and thresholds: `vlgrasp.langgrasp.evaluate.grasp_benchmark.evaluate_grasp_benchmark`."""
    from vlgrasp.langgrasp.evaluate.grasp_benchmark import evaluate_grasp_benchmark

    return evaluate_grasp_benchmark(module, dataset, mode="label-free", size=size, bf16=bf16,
                                    **thresholds)
