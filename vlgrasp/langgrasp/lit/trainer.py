"""Lightning's `Trainer` with `precision: auto`: bf16-mixed only where this machine computes
bf16 natively and faster (`vlgrasp.core.precision`), else 32-true; every other value as Lightning
takes it.  The choice and its reason are logged and kept as `trainer.precision_choice`."""

from __future__ import annotations

import logging

import lightning as L

from vlgrasp.core.precision import PrecisionChoice, resolve_precision

log = logging.getLogger(__name__)


class Trainer(L.Trainer):
    """`lightning.Trainer` whose `precision` also takes `"auto"` (the default).

    Args:
        precision: "auto" (by capability: see `vlgrasp.core.precision.resolve_precision`), or any
            of Lightning's values ("32-true", "bf16-mixed", "16-mixed", 32, …), kept as given.
        **kwargs: every other `lightning.Trainer` argument.
    """

    def __init__(self, *, precision: str | int | None = "auto", **kwargs):
        self.precision_choice: PrecisionChoice = resolve_precision(
            precision, kwargs.get("accelerator", "auto"))
        message = (f"precision {self.precision_choice.precision} "
                   f"({self.precision_choice.reason})")
        log.info(message)
        print(f"[vlgrasp] {message}", flush=True)
        super().__init__(precision=self.precision_choice.precision, **kwargs)
