"""Learn the appearance embedding (`python -m vlgrasp.teaching.appearance --out P` runs this).

Views of training-pool identities (catalogue types and the *seen* random shapes; never the
novel split's) are rendered on the synthetic table (`appearance_views`), and `AppearanceNet` is
trained with a supervised contrastive loss (each crop's positives are the other views of its
identity in the batch), with random quarter turns and flips of the crops as augmentation (a
top-down view turned is the object turned about z).  The "known" threshold is then learnt from
held-back training identities: the cosine half-way between the typical same-identity and
different-identity similarity (`known_threshold`).  Everything is seeded: the same arguments
give the same network.
"""

from __future__ import annotations

import time

import numpy as np
import torch

from vlgrasp.teaching.appearance.network import AppearanceEmbedder, AppearanceNet

DEFAULT_OUT = "runs/appearance/appearance.pt"
TEMPERATURE = 0.1


def augment(crops: torch.Tensor, gen: torch.Generator) -> torch.Tensor:
    """Each crop turned by a random multiple of 90° and maybe mirrored."""
    k = torch.randint(0, 4, (crops.shape[0],), generator=gen)
    flip = torch.rand(crops.shape[0], generator=gen) < 0.5
    out = torch.empty_like(crops)
    for i in range(crops.shape[0]):
        c = torch.rot90(crops[i], int(k[i]), dims=(1, 2))
        out[i] = torch.flip(c, dims=(2,)) if flip[i] else c
    return out


def supcon_loss(z: torch.Tensor, ids: torch.Tensor) -> torch.Tensor:
    """Supervised contrastive loss (mean over anchors with a positive) of unit vectors `z`."""
    sim = z @ z.T / TEMPERATURE  # (B, B)
    eye = torch.eye(len(z), dtype=torch.bool)
    sim = sim.masked_fill(eye, -1e9)
    pos = (ids[:, None] == ids[None, :]) & ~eye
    log_prob = sim - torch.logsumexp(sim, dim=1, keepdim=True)
    has = pos.any(1)
    return -((log_prob * pos).sum(1)[has] / pos.sum(1)[has]).mean()


def batches(identity: np.ndarray, per_batch: int, per_id: int, rng: np.random.Generator,
            group: np.ndarray | None = None):
    """Index batches of about `per_batch` identities × `per_id` views each (forever); the
    identities of one `group` (colour twins) come into a batch together, as hard negatives."""
    by_id = {int(i): np.nonzero(identity == i)[0] for i in np.unique(identity)}
    usable = [i for i, v in by_id.items() if len(v) >= 2]
    group_of = {i: (int(group[by_id[i][0]]) if group is not None else i) for i in usable}
    members: dict[int, list[int]] = {}
    for i in usable:
        members.setdefault(group_of[i], []).append(i)
    while True:
        picked: list[int] = []
        for g in rng.permutation(list(members)):
            if len(picked) >= per_batch:
                break
            picked += members[int(g)]
        chosen = np.asarray(picked)
        yield np.concatenate([rng.choice(by_id[int(i)], size=per_id,
                                         replace=len(by_id[int(i)]) < per_id)
                              for i in chosen])


def train_net(crops: np.ndarray, identity: np.ndarray, steps: int, seed: int,
              width: int = 16, dim: int = 64, lr: float = 3e-3, log=None,
              group: np.ndarray | None = None) -> AppearanceNet:
    """An `AppearanceNet` trained on (crops, identity) for `steps` Adam steps (`group`: the
    colour-twin group of each crop, see `batches`)."""
    torch.manual_seed(seed)
    gen = torch.Generator().manual_seed(seed)
    rng = np.random.default_rng(seed)
    net = AppearanceNet(width=width, dim=dim)
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, max(steps, 1))
    x_all, y_all = torch.from_numpy(crops), torch.from_numpy(identity)
    net.train()
    for step, idx in zip(range(steps), batches(identity, 24, 3, rng, group), strict=False):
        x = augment(x_all[idx], gen)
        loss = supcon_loss(net(x), y_all[idx])
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        if log and (step % 50 == 0 or step == steps - 1):
            log(f"step {step}: loss {loss.item():.3f}")
    return net.eval()


@torch.no_grad()
def known_threshold(net: AppearanceNet, crops: np.ndarray, identity: np.ndarray) -> float:
    """The cosine between the median best same-identity and median best other-identity
    similarity: an object closer than this to a taught view is that object."""
    z = net.eval()(torch.from_numpy(crops)).numpy()
    sim = z @ z.T
    np.fill_diagonal(sim, -np.inf)
    same = identity[:, None] == identity[None, :]
    best_same = np.where(same, sim, -np.inf).max(1)
    best_other = np.where(~same, sim, -np.inf).max(1)
    ok = np.isfinite(best_same) & np.isfinite(best_other)
    return float((np.median(best_same[ok]) + np.median(best_other[ok])) / 2.0)


def build_embedder(identities: int, views: int, steps: int, seed: int,
                   log=None) -> AppearanceEmbedder:
    """Render, train and calibrate; the embedder with a record of how it was made."""
    from vlgrasp.data.synthetic.generate import _client
    from vlgrasp.tabletop.scene import TableScene
    from vlgrasp.teaching.appearance.views import render_views, seen_specs, shape_key

    t0 = time.perf_counter()
    rng = np.random.default_rng([seed, 26])
    table = TableScene(_client())
    held = max(8, identities // 8)  # identities kept back to learn the threshold
    specs = seen_specs(rng, identities + held)
    train = render_views(table, specs[:identities], views, rng)
    calib = render_views(table, specs[identities:], views, rng)
    render_s = time.perf_counter() - t0
    if log:
        log(f"rendered {len(train.crops)} + {len(calib.crops)} crops in {render_s:.0f} s")
    keys = {}
    group_of_id = [keys.setdefault(shape_key(sp), len(keys)) for sp in train.specs]
    group = np.asarray([group_of_id[i] for i in train.identity])
    net = train_net(train.crops, train.identity, steps, seed, log=log, group=group)
    threshold = known_threshold(net, calib.crops, calib.identity)
    info = {"identities": identities, "views": views, "steps": steps, "seed": seed,
            "crops": int(len(train.crops)), "render_s": round(render_s, 1),
            "train_s": round(time.perf_counter() - t0 - render_s, 1)}
    return AppearanceEmbedder(net, threshold, info)
