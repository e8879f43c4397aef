"""Phrasing grammars: words that keep a description's meaning, a held-out grammar that shares
no construction with training's, and rephrased test splits that keep their referents."""

from __future__ import annotations

import re

import numpy as np
import pytest

from vlgrasp.core.world import Camera, World, WorldObject
from vlgrasp.data.datasets.refcoco import load_refer
from vlgrasp.data.synthetic.dataset import generate_dataset
from vlgrasp.data.synthetic.expressions import choose_expressions, command_text, realize
from vlgrasp.data.synthetic.generate import GeneratorConfig
from vlgrasp.data.synthetic.phrasing import (
    HELDOUT,
    RICH,
    construction_sets,
    noun_options,
    phrase,
    plural,
    typo,
)
from vlgrasp.data.synthetic.phrasing import realize as grammar_realize
from vlgrasp.data.synthetic.rephrase import RephraseError, rephrase_dataset
from vlgrasp.language.semantics import Ref, clear_referent

CAM = Camera(100, 100, np.eye(3).tolist(), np.eye(4).tolist())


def world(*objs: tuple[str, str, str, str, float, float]) -> World:
    """Objects (id, type, color, size, u, v) as 10×10 px boxes centred at (u, v)."""
    objects = [WorldObject(id=i, type=t, color=c, size=s, position=[0.0, 0.0, 0.0],
                           orientation=None, extent=None, bbox=[u - 5, v - 5, 10, 10])
               for i, t, c, s, u, v in objs]
    return World(time=0.0, camera=CAM, robot_base=None, objects=objects)


SCENE = world(("a", "cube", "red", "small", 10, 50), ("b", "jenga", "blue", "large", 40, 50),
              ("c", "unknown", "green", "small", 70, 50), ("d", "mug", "red", "large", 90, 80))


def test_template_phrasing_is_the_original_generator():
    ref = Ref(type="cube", color="red", place="left")
    for seed in range(20):
        a, b = np.random.default_rng(seed), np.random.default_rng(seed)
        assert phrase(None, ref, a) == command_text(realize(ref, b), b)
    assert choose_expressions(SCENE, SCENE.objects[0], np.random.default_rng(0)) == \
        choose_expressions(SCENE, SCENE.objects[0], np.random.default_rng(0),
                           phrasing="template")


@pytest.mark.parametrize("key", ["commands", "noun_phrases", "nouns", "places", "relations"])
def test_heldout_grammar_shares_no_construction_or_word_with_training(key):
    training = construction_sets(None)[key] | construction_sets(RICH)[key]
    held = construction_sets(HELDOUT)[key]
    assert held and not held & training, held & training


def test_rich_grammar_extends_the_template_one():
    for key, words in construction_sets(None).items():
        assert words <= construction_sets(RICH)[key] | {"between {a} and {b}"}, key


@pytest.mark.parametrize("g", [RICH, HELDOUT], ids=lambda g: g.name)
def test_each_field_is_written_with_its_own_words_only(g):
    ref = Ref(type="mug", color="red", size="large", place="front")
    for seed in range(40):
        text = grammar_realize(g, ref, np.random.default_rng(seed), SCENE)
        assert any(w in text for w in g.colors["red"]), text
        assert any(re.search(rf"\b{w}\b", text) for w in g.sizes["large"]), text
        assert any(w in text for w in g.nouns["mug"]), text
        assert any(w in text for w in g.places["front"]), text
        others = [w for c, ws in g.colors.items() if c != "red" for w in ws]
        assert not any(re.search(rf"\b{w}\b", text) for w in others), text
        assert not any(w in text for w in g.sizes["small"]), text


def test_a_shared_noun_is_used_only_where_it_names_one_type():
    cube = Ref(type="cube", color="red")
    assert "block" not in noun_options(RICH, cube, SCENE)  # a jenga block is there too
    alone = world(("a", "cube", "red", "small", 10, 50), ("d", "mug", "red", "large", 90, 80))
    assert "block" in noun_options(RICH, cube, alone)
    assert "block" in RICH.nouns["jenga"]  # the noun really is shared


def test_random_shapes_are_described_by_their_look_and_known_objects_are_not():
    shape, known = Ref(color="green"), Ref(color="blue")
    assert clear_referent(shape, SCENE) == "c" and clear_referent(known, SCENE) == "b"
    assert set(RICH.unknown_nouns) <= set(noun_options(RICH, shape, SCENE))
    assert not set(RICH.unknown_nouns) & set(noun_options(RICH, known, SCENE))


def test_the_pair_construction_needs_exactly_two_candidates():
    two = world(("a", "cube", "red", "small", 10, 50), ("b", "cube", "blue", "small", 60, 50))
    ref = Ref(type="cube", ordinal=(1, "left"))
    texts = {grammar_realize(RICH, ref, np.random.default_rng(s), two) for s in range(60)}
    assert any("of the two cubes" in t for t in texts)
    assert not any("of the two" in t for s in range(60)
                   for t in [grammar_realize(RICH, ref, np.random.default_rng(s), SCENE)])


@pytest.mark.parametrize("word, expected", [("cube", "cubes"), ("box", "boxes"),
                                            ("teddy", "teddies"), ("rubber duck",
                                                                   "rubber ducks"),
                                            ("one", "ones")])
def test_plural(word, expected):
    assert plural(word) == expected


def test_a_typo_swaps_two_inner_neighbouring_letters():
    rng = np.random.default_rng(0)
    for _ in range(30):
        out = typo("pick up the purple cylinder", rng)
        changed = [(a, b) for a, b in zip("pick up the purple cylinder".split(), out.split(),
                                          strict=True) if a != b]
        assert len(changed) == 1
        a, b = changed[0]
        assert sorted(a) == sorted(b) and a[0] == b[0] and len(a) >= 5
    assert typo("the red cup", rng) == "the red cup"


def test_rephrased_test_splits_keep_their_referents_in_new_words(eval_synthetic, tmp_path):
    out = tmp_path / "heldout"
    counts = rephrase_dataset(eval_synthetic, out, "heldout", seed=1)
    src = load_refer(eval_synthetic / "refcoco", "synthetic", "unc")
    new = load_refer(out / "refcoco", "synthetic", "unc")
    kept = [r for r in src.refs if r["split"] in ("testA", "testB", "novel")]
    assert sum(counts["sentences"].values()) == sum(len(r["sentences"]) for r in kept) > 0
    assert [(r["ref_id"], r["ann_id"], r["split"]) for r in new.refs] == \
        [(r["ref_id"], r["ann_id"], r["split"]) for r in kept]
    old_text = {s["sent"] for r in kept for s in r["sentences"]}
    new_text = [s["sent"] for r in new.refs for s in r["sentences"]]
    assert not old_text & set(new_text)
    assert (out / "refcoco" / "images").is_symlink()
    again = tmp_path / "again"
    rephrase_dataset(eval_synthetic, again, "heldout", seed=1)
    assert (again / "refcoco/synthetic/refs(unc).p").read_bytes() == \
        (out / "refcoco/synthetic/refs(unc).p").read_bytes()


def test_rephrase_refuses_its_source_and_sentences_it_cannot_read(eval_synthetic, tmp_path):
    with pytest.raises(RephraseError, match="overwrite its source"):
        rephrase_dataset(eval_synthetic, eval_synthetic)
    rich = tmp_path / "rich"
    rephrase_dataset(eval_synthetic, rich, "rich", seed=0)
    with pytest.raises(RephraseError, match="sent_id .* not a sentence of the template"):
        rephrase_dataset(rich, tmp_path / "twice", "heldout")


def test_rich_generation_writes_other_words_for_the_same_scenes(eval_synthetic, tmp_path):
    cfg = GeneratorConfig(seed=5, scenes=14, jacquard_every=0, cornell_every=0, size=96,
                          phrasing="rich")
    out = tmp_path / "rich"
    generate_dataset(cfg, out, workers=1, progress=False)
    a = load_refer(eval_synthetic / "refcoco", "synthetic", "unc")
    b = load_refer(out / "refcoco", "synthetic", "unc")
    assert [r["ann_id"] for r in a.refs] == [r["ann_id"] for r in b.refs]
    assert (eval_synthetic / "refcoco/worlds").exists()
    for name in sorted(p.name for p in (eval_synthetic / "refcoco/worlds").iterdir()):
        assert (eval_synthetic / "refcoco/worlds" / name).read_bytes() == \
            (out / "refcoco/worlds" / name).read_bytes()
    assert [s["sent"] for r in a.refs for s in r["sentences"]] != \
        [s["sent"] for r in b.refs for s in r["sentences"]]
    with pytest.raises(ValueError, match="phrasing must be one of"):
        GeneratorConfig(phrasing="shakespeare")
