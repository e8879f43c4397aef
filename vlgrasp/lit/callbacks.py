"""Callbacks: a one-line summary per epoch, readable in a log file as well as a terminal."""

from __future__ import annotations

import time

import lightning as L


class EpochSummary(L.Callback):
    """Prints `epoch N [stage] loss … val/acc … (T s)` at the end of every training epoch
    (after its validation, whose hooks run before the module has logged)."""

    def __init__(self):
        self.start = time.perf_counter()

    def on_train_epoch_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        m = trainer.callback_metrics
        parts = [f"epoch {trainer.current_epoch}",
                 f"[{pl_module.stage_of(trainer.current_epoch)}]"]
        for key in ("train/loss", "val/category_acc", "val/acc", "val/miou", "val/j1",
                    "val/refgrasp"):
            if key in m:
                parts.append(f"{key} {float(m[key]):.4f}")
        parts.append(f"({time.perf_counter() - self.start:.0f} s)")
        if trainer.is_global_zero:  # one line per epoch, not one per DDP rank
            print(" ".join(parts), flush=True)
