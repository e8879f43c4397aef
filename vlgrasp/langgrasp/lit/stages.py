"""The training schedule as data: the stages in order, each with the module argument giving its
length in epochs, the parts it trains, the training steps it runs and the loss terms they give.

`LanguageGraspModule.training_step` runs the steps of the current epoch's stage, and the
trainer's `max_epochs` is the stages' sum (`StageSchedule.total_epochs`; `vlgrasp.cli.train`
sets it, and refuses a config whose `trainer.max_epochs` differs).  Epochs past the last stage
(a Trainer driven by hand for longer) stay in the last one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

GROUNDING_LOSSES = ("loss_l1", "loss_giou", "loss_center", "loss_attributes", "loss_refine_l1",
                    "loss_refine_giou")
GRASP_LOSSES = ("loss_quality", "loss_angle", "loss_width", "loss_verify", "loss_verify_width")


@dataclass(frozen=True)
class Stage:
    """One stage of training.

    Attributes:
        name: what the logs and `stage_of` call it.
        epochs_arg: the `LanguageGraspModule` argument (and checkpoint hyper-parameter) that
            holds its length.
        trains: the parts its losses reach, in words.
        steps: the training steps it runs, in order: `attributes` (visual branch and attribute
            head on turned and mirrored images), `ground` (sentences → boxes), `grasp` (the
            decoder, and the verifier when there is one, on the true boxes).
        losses: the loss terms those steps can give (each only with its part and labels).
        needs_grasps: a batch without grasp labels has nothing to teach it (the step is
            skipped).
    """

    name: str
    epochs_arg: str
    trains: str
    steps: tuple[str, ...]
    losses: tuple[str, ...]
    needs_grasps: bool = False


STAGES: tuple[Stage, ...] = (
    Stage("attributes", "attribute_epochs", "visual branch, token attribute head",
          ("attributes",), ("loss_attributes",)),
    Stage("grounding", "grounding_epochs",
          "text projection, visual branch, fusion, box head, box refiner",
          ("ground",), GROUNDING_LOSSES),
    Stage("grasp", "grasp_epochs", "grasp decoder, grasp verifier", ("grasp",), GRASP_LOSSES,
          needs_grasps=True),
    Stage("joint", "joint_epochs", "everything", ("ground", "grasp"),
          GROUNDING_LOSSES + GRASP_LOSSES),
)
STAGE_NAMES = tuple(s.name for s in STAGES)


class StageSchedule:
    """Which stage each epoch is in, from the stages' lengths.

    Args:
        epochs: {`Stage.epochs_arg`: epochs}, e.g. the module's hyper-parameters; a stage
            not named lasts 0 epochs.
    """

    def __init__(self, epochs: dict):
        lengths = [int(epochs.get(s.epochs_arg, 0) or 0) for s in STAGES]
        if any(n < 0 for n in lengths):
            raise ValueError(f"stage lengths must be >= 0, got "
                             f"{dict(zip((s.epochs_arg for s in STAGES), lengths, strict=True))}")
        self.edges = np.cumsum([0, *lengths])  # (len(STAGES) + 1,) first epoch of each stage

    @property
    def total_epochs(self) -> int:
        """The trainer's `max_epochs`: every stage's epochs."""
        return int(self.edges[-1])

    def index_of(self, epoch: int) -> int:
        """The position in `STAGES` of the stage `epoch` (0-based) is in."""
        ends = self.edges[1:-1]  # where every stage but the last ends
        return int(np.searchsorted(ends, epoch, side="right"))

    def stage_of(self, epoch: int) -> Stage:
        return STAGES[self.index_of(epoch)]

    def bounds(self, epoch: int) -> tuple[int, int]:
        """(first, end) epochs of the stage `epoch` is in (end exclusive)."""
        k = self.index_of(epoch)
        return int(self.edges[k]), int(self.edges[k + 1])

    def runs(self, step: str) -> bool:
        """Whether any stage with epochs runs the training step `step` (`Stage.steps`)."""
        return any(step in s.steps and b > a
                   for s, a, b in zip(STAGES, self.edges[:-1], self.edges[1:], strict=True))

    def grasps_trained(self, epoch: int) -> bool:
        """Whether a stage with a grasp step has begun by `epoch` (before it the decoder is
        untrained and its answers are not worth scoring)."""
        return any("grasp" in s.steps for s in STAGES[:self.index_of(epoch) + 1])


def check_max_epochs(max_epochs: int | None, schedule: StageSchedule, where: str) -> int:
    """The trainer's `max_epochs`: the schedule's total when `max_epochs` is None; ValueError
    naming `where` and every stage's length when an explicit value differs from it."""
    total = schedule.total_epochs
    if max_epochs is None:
        return total
    if int(max_epochs) != total:
        lengths = ", ".join(f"{s.epochs_arg} {int(b - a)}" for s, a, b in
                            zip(STAGES, schedule.edges[:-1], schedule.edges[1:], strict=True))
        raise ValueError(f"{where}: trainer.max_epochs is {max_epochs} but the stages last "
                         f"{total} epochs ({lengths}); leave max_epochs out (it is derived from "
                         "the stages) or change the stages' epochs")
    return total
