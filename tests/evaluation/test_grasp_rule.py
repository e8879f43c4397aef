"""`evaluate.py grasp` options: the rectangle rule its JSON names (``rule``, beside GR-ConvNet's
angle ≤ 30°, IoU > 0.25) follows the flags, and the Jacquard depth kind is an option."""

from __future__ import annotations

import argparse

import pytest

from vlgrasp.langgrasp.evaluate.grasp_cli import add_benchmark_args, metric_options
from vlgrasp.langgrasp.evaluate.tables import metric_note


def parse(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_benchmark_args(parser)
    return parser.parse_args(list(argv))


def test_default_rule_is_named_beside_grconvnets():
    rule = metric_note(metric_options(parse()))
    assert "angle difference < 30°" in rule and "rectangle IoU > 0.25" in rule
    assert "GR-ConvNet counts <= 30°" in rule


def test_inclusive_angle_is_grconvnets_edge():
    rule = metric_note(metric_options(parse("--angle-inclusive")))
    assert "angle difference <= 30° (GR-ConvNet's edge" in rule and "IoU > 0.25" in rule


@pytest.mark.parametrize("argv, part", [(("--angle-threshold", "20"), "< 20°"),
                                        (("--iou-threshold", "0.5", "--iou-inclusive"),
                                         "IoU >= 0.5")])
def test_rule_follows_the_thresholds(argv, part):
    assert part in metric_note(metric_options(parse(*argv)))


def test_jacquard_depth_option():
    assert parse().jacquard_depth == "perfect"
    assert parse("--jacquard-depth", "stereo").jacquard_depth == "stereo"
    with pytest.raises(SystemExit):
        parse("--jacquard-depth", "kinect")
