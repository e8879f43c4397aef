"""Output contracts of the model parts and parity of the text branch with transformers."""

from __future__ import annotations

import pytest
import torch
from helpers import tiny_config
from transformers import BertModel, BertTokenizerFast

from vlgrasp.langgrasp.lit.module import LanguageGraspModule
from vlgrasp.langgrasp.model.box_head import PooledBoxHead
from vlgrasp.langgrasp.model.config import RefinerConfig
from vlgrasp.langgrasp.model.fusion import Fusion
from vlgrasp.langgrasp.model.grasp_decoder import GraspDecoder
from vlgrasp.langgrasp.model.language_grasp import box_region
from vlgrasp.langgrasp.model.text_encoder import build_text_encoder, default_bert_path
from vlgrasp.langgrasp.model.visual_encoder import build_visual_encoder
from vlgrasp.langgrasp.predictor import answer


@pytest.fixture(scope="module")
def text_encoder():
    return build_text_encoder(out_dim=64, freeze=True)


def test_text_branch_matches_transformers_bert(text_encoder):
    path = str(default_bert_path())
    ref = BertModel.from_pretrained(path, local_files_only=True, add_pooling_layer=False).eval()
    tok = BertTokenizerFast.from_pretrained(path, local_files_only=True)
    sentences = ["pick up the red cube left of the mug", "Hand me the ball."]
    ours = text_encoder.tokenize(sentences)
    theirs = tok(sentences, padding="max_length", max_length=40, return_tensors="pt")
    assert torch.equal(ours["input_ids"], theirs["input_ids"])
    with torch.no_grad():
        a = text_encoder.bert_features(ours["input_ids"], ours["attention_mask"])
        b = ref(**theirs).last_hidden_state
    m = theirs["attention_mask"].bool()
    assert torch.allclose(a[m], b[m], atol=1e-5)


def test_long_sentences_are_segmented_not_truncated(text_encoder):
    long = " ".join(["the red cube"] * 30)  # 90 words → 3 segments of ≤ 38 pieces
    tok = text_encoder.tokenize([long, "the mug"])
    n_pieces = len(text_encoder.tokenizer(long, add_special_tokens=False)["input_ids"])
    segments = -(-n_pieces // 38)
    assert tok["input_ids"].shape == (2, segments * 40)
    real = tok["attention_mask"][0].sum().item()
    assert real == n_pieces + 2 * segments  # every word piece kept, plus [CLS]/[SEP] each
    out = text_encoder(tok["input_ids"], tok["attention_mask"])
    assert out["features"].shape == (2, segments * 40, 64)
    assert out["mask"][1].sum() == 4  # [CLS] the mug [SEP]


@pytest.mark.parametrize("text", ["", "   \t"])
def test_empty_instruction_is_an_error(text_encoder, text):
    with pytest.raises(ValueError, match="empty instruction"):
        text_encoder.tokenize([text])


def test_visual_encoder_tokens_follow_the_stride():
    enc = build_visual_encoder("tiny", d_model=64, num_layers=1, nhead=4, dim_feedforward=64)
    out = enc(torch.randn(2, 3, 224, 160))
    assert out["grid"] == (14, 10)
    assert out["tokens"].shape == out["pos"].shape == (2, 140, 64)


def test_fusion_and_box_head_contracts():
    fusion = Fusion(64, 2, 4, 64, 64, dropout=0.0)
    v, pos = torch.randn(3, 35, 64), torch.randn(3, 35, 64)
    t = torch.randn(3, 6, 64)
    mask = torch.tensor([[1] * 6, [1] * 3 + [0] * 3, [1] * 2 + [0] * 4], dtype=torch.bool)
    out = fusion(v, pos, t, mask, need_attention=True)
    assert out["visual"].shape == (3, 35, 64) and out["text"].shape == (3, 6, 64)
    assert torch.allclose(out["text_attention"].sum(-1), torch.ones(3), atol=1e-5)
    # Padding tokens must not matter: change them, the visual stream stays the same.
    t2 = t.clone()
    t2[1, 3:] = 100.0
    out2 = fusion(v, pos, t2, mask)
    assert torch.allclose(out["visual"][1], out2["visual"][1], atol=1e-5)
    head = PooledBoxHead(64, 32)
    boxes = head(out["visual"], (5, 7))
    assert boxes["pred_boxes"].shape == (3, 4)
    assert boxes["pred_boxes"].min() >= 0 and boxes["pred_boxes"].max() <= 1
    assert torch.allclose(boxes["box_attention"].sum(-1), torch.ones(3), atol=1e-5)


def test_evaluation_box_frames_the_likelier_of_two_objects():
    """Scores split 60/40 between two far-apart cells: the training-mode (global) mean lands
    between the objects, the evaluation-mode (5×5 window) box on the likelier one."""
    head = PooledBoxHead(4, 8)
    grid, n = (7, 7), 49
    logits = torch.full((1, n), -30.0)
    logits[0, 8], logits[0, 48] = 0.4, 0.0  # cells (1, 1) and (6, 6)
    # A head whose MLP outputs these scores, zero offsets and a 0.1 box everywhere.
    with torch.no_grad():
        for layer in head.mlp:
            if isinstance(layer, torch.nn.Linear):
                layer.weight.zero_()
                layer.bias.zero_()
        head.mlp[-1].bias[3:] = torch.logit(torch.tensor(0.1))
    tokens = torch.zeros(1, n, 4)
    head.mlp[-1].register_forward_hook(
        lambda m, i, o: o + logits.unsqueeze(-1) * torch.tensor([1.0, 0, 0, 0, 0]))
    head.train()
    between = head(tokens, grid)["pred_boxes"][0]
    head.eval()
    local = head(tokens, grid)["pred_boxes"][0]
    centre = torch.tensor([1.5 / 7, 1.5 / 7])
    assert torch.allclose(local[:2], centre, atol=1e-4)
    assert torch.allclose(local[2:], torch.tensor([0.1, 0.1]), atol=1e-5)
    assert (between[:2] - centre).norm() > 0.15  # pulled toward the other object
    head.window = None  # every token: the training-mode mean again
    assert torch.allclose(head(tokens, grid)["pred_boxes"][0], between, atol=1e-6)


@pytest.mark.parametrize("widths", [(8, 16), (8, 16, 32)])
def test_grasp_decoder_maps_match_the_input_size(widths):
    dec = GraspDecoder(widths=widths, d_model=32, num_layers=2, nhead=4, dim_feedforward=64)
    depth = torch.randn(2, 1, 96, 128)
    region = box_region(torch.tensor([[0.5, 0.5, 0.3, 0.2]] * 2), 96, 128)
    out = dec(depth, region)
    for key in ("quality", "cos2", "sin2", "width"):
        assert out[key].shape == (2, 1, 96, 128)
    assert 0 <= out["quality"].min() and out["quality"].max() <= 1
    assert -1 <= out["cos2"].min() and out["sin2"].max() <= 1
    assert 0 <= out["width"].min() and out["width"].max() <= 1
    with pytest.raises(ValueError, match="multiple of"):
        dec(torch.randn(1, 1, 100, 100), torch.zeros(1, 1, 100, 100))


def test_box_region_covers_the_grown_box():
    region = box_region(torch.tensor([[0.5, 0.25, 0.2, 0.1]]), 100, 200)[0, 0]
    ys, xs = torch.nonzero(region, as_tuple=True)
    assert region.sum() > 0
    assert xs.min() >= 200 * (0.5 - 0.12) - 1 and xs.max() <= 200 * (0.5 + 0.12)
    assert ys.min() >= 100 * (0.25 - 0.06) - 1 and ys.max() <= 100 * (0.25 + 0.06)


def _queries(sentences: list[str], index: list[int]) -> dict:
    """A collated batch of two random images (and normalised depth) and `sentences`."""
    return {"images": torch.randn(2, 3, 224, 224), "depth": torch.randn(2, 1, 224, 224),
            "sentences": sentences, "image_index": torch.tensor(index)}


def _image(batch: dict, i: int, sentence: int) -> dict:
    """The batch's image `i` alone with its sentence number `sentence`."""
    return {"images": batch["images"][i:i + 1], "depth": batch["depth"][i:i + 1],
            "sentences": [batch["sentences"][sentence]], "image_index": torch.tensor([0])}


def test_query_path_decouples_images_and_queries():
    torch.manual_seed(0)
    module = LanguageGraspModule(model=tiny_config()).eval()
    batch = _queries(["the red cube", "the mug", "the duck on the left"], [0, 1, 1])
    res = answer(module, batch, keep_maps=True)
    alone = answer(module, _image(batch, 1, 1))
    assert res["out"]["pred_boxes"].shape == (3, 4)
    assert res["maps"]["quality"].shape == (3, 1, 224, 224) and len(res["grasps"]) == 3
    assert torch.allclose(res["out"]["pred_boxes"][1], alone["out"]["pred_boxes"][0],
                          atol=1e-5)
    torch.testing.assert_close(res["grasps"][1], alone["grasps"][0], atol=1e-4, rtol=1e-4)


def test_refiner_answers_with_its_box_and_keeps_the_coarse_one():
    torch.manual_seed(0)
    cfg = tiny_config()
    plain = LanguageGraspModule(model=cfg).eval()
    cfg.refiner = RefinerConfig(crop=32, width=16, hidden=64)
    module = LanguageGraspModule(model=cfg).eval()
    module.load_state_dict(plain.state_dict(), strict=False)  # same parts, plus the refiner
    batch = _queries(["the red cube", "the mug"], [1, 1])
    res = answer(module, batch, keep_maps=True)
    ref = answer(plain, batch)
    out = res["out"]
    with torch.no_grad():
        again = module.net.refine(batch["images"], batch["depth"], ref["out"]["pred_boxes"],
                                  batch["image_index"])
        grasp = module.net.grasp(batch["depth"][batch["image_index"]], out["pred_boxes"])
    torch.testing.assert_close(out["pred_boxes_coarse"], ref["out"]["pred_boxes"])
    torch.testing.assert_close(out["pred_boxes"], again)
    assert not torch.allclose(out["pred_boxes"], ref["out"]["pred_boxes"])
    # The grasp maps are computed in the refined box's region.
    torch.testing.assert_close(res["maps"]["quality"], grasp["quality"])


def test_top_text_layers_train_and_the_rest_stays_frozen():
    enc = build_text_encoder(out_dim=64, freeze=True, train_layers=2)
    layers = enc.bert.encoder.layer
    assert not enc.frozen
    assert all(p.requires_grad for layer in layers[-2:] for p in layer.parameters())
    assert not any(p.requires_grad for layer in layers[:-2] for p in layer.parameters())
    assert not any(p.requires_grad for p in enc.bert.embeddings.parameters())
    tok = enc.tokenize(["the red cube", "the mug on the left"])
    enc(tok["input_ids"], tok["attention_mask"])["features"].sum().backward()
    assert layers[-1].output.dense.weight.grad is not None
    assert layers[0].output.dense.weight.grad is None
    module = LanguageGraspModule(model={**tiny_config().__dict__,
                                        "text": {"freeze": True, "train_layers": 1}})
    assert module.text_cache is None  # features change as the top layer trains
    with pytest.raises(ValueError, match="train_layers must lie in"):
        build_text_encoder(freeze=True, train_layers=7)


@pytest.mark.parametrize("padded", [False, True])
def test_explicit_attention_matches_the_fused_kernel(padded, monkeypatch):
    """The explicit form that short CPU attention takes gives the fused kernel's outputs and
    gradients, padding masked alike."""
    from vlgrasp.langgrasp.model import attention

    torch.manual_seed(0)
    mha = attention.MultiHeadAttention(32, 4)
    q_in, kv = torch.randn(3, 20, 32), torch.randn(3, 7, 32)
    padding = torch.zeros(3, 7, dtype=torch.bool)
    if padded:
        padding[1, 4:] = True
    results = []
    for mode in ("always", "never"):
        monkeypatch.setitem(attention.EXPLICIT, "mode", mode)
        mha.zero_grad()
        out, _ = mha(q_in, kv, kv, padding)
        out.square().sum().backward()
        results.append((out.detach(), mha.q.weight.grad.clone(), mha.k.weight.grad.clone()))
    for a, b in zip(*results, strict=True):
        assert torch.allclose(a, b, atol=1e-5)
    monkeypatch.setitem(attention.EXPLICIT, "mode", "auto")  # the rule: short keys on CPU
    assert attention.explicit_attention(torch.zeros(1, 4, 196, 8), torch.zeros(1, 4, 14, 8))
    assert not attention.explicit_attention(torch.zeros(1, 4, 196, 8),
                                            torch.zeros(1, 4, 196, 8))
