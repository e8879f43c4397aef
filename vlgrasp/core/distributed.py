"""Several processes (Lightning DDP over GPUs and nodes) computing one metric.

Two defaults would make a metric on N processes differ from the single-process one: Lightning
gives evaluation loaders a `DistributedSampler` that pads every rank to the same length by
repeating samples (they would count twice), and `self.log(..., sync_dist=True)` averages the
ranks' ratios (wrong whenever ranks hold different numbers of queries).  So evaluation shards
here are disjoint and unpadded, and meters add their raw sums and counts across ranks.
Without an initialised process group (one process) every helper is the identity.
"""

from __future__ import annotations

import torch
import torch.distributed as dist
from torch.utils.data import Dataset, DistributedSampler


def is_distributed() -> bool:
    """True inside an initialised process group of more than one rank."""
    return dist.is_available() and dist.is_initialized() and dist.get_world_size() > 1


def evaluation_sampler(dataset: Dataset) -> DistributedSampler | None:
    """For evaluation loaders: under DDP, every world-size-th item for this rank, in order, no
    padding (Lightning keeps a loader's own `DistributedSampler`); None in one process."""
    if not is_distributed():
        return None
    from lightning.pytorch.overrides.distributed import UnrepeatedDistributedSampler

    return UnrepeatedDistributedSampler(dataset, shuffle=False)


def all_reduce_sums(values: dict[str, float]) -> dict[str, float]:
    """`values` summed key by key over all ranks (float64, exact for counts below 2⁵³).

    A collective: every rank must call it with the same keys.  Returns a copy in one process.
    """
    if not is_distributed():
        return dict(values)
    keys = sorted(values)
    device = (torch.device("cuda", torch.cuda.current_device())
              if dist.get_backend() == "nccl" else torch.device("cpu"))  # NCCL reduces on GPU
    summed = torch.tensor([float(values[k]) for k in keys], dtype=torch.float64, device=device)
    dist.all_reduce(summed, op=dist.ReduceOp.SUM)
    return dict(zip(keys, summed.tolist(), strict=True))
