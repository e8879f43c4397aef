"""Callbacks: a one-line summary per epoch, readable in a log file as well as a terminal."""

from __future__ import annotations

import time

import lightning as L


class EpochSummary(L.Callback):
    """Prints `epoch N [stage] loss … val/acc … (T s)` at the end of every training epoch
    (after its validation, whose hooks run before the module has logged). Validation figures
    appear only on the epochs that validated (`trainer.check_val_every_n_epoch`), so an older
    epoch's are never shown as this one's."""

    def __init__(self):
        self.start = time.perf_counter()
        self.validated = -1  # the last epoch whose validation ran

    def on_validation_epoch_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if not trainer.sanity_checking:
            self.validated = trainer.current_epoch

    def on_train_epoch_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        m = trainer.callback_metrics
        parts = [f"epoch {trainer.current_epoch}",
                 f"[{pl_module.stage_of(trainer.current_epoch)}]"]
        keys = ["train/loss"]
        if self.validated == trainer.current_epoch:
            keys += ["val/category_acc", "val/acc", "val/miou", "val/j1", "val/refgrasp"]
        for key in keys:
            if key in m:
                parts.append(f"{key} {float(m[key]):.4f}")
        parts.append(f"({time.perf_counter() - self.start:.0f} s)")
        if trainer.is_global_zero:  # one line per epoch, not one per DDP rank
            print(" ".join(parts), flush=True)
