"""Precision by capability: bf16 only with native bf16 and a probe that shows it faster."""

from __future__ import annotations

import warnings

import pytest

from vlgrasp.core import precision as P


def test_choose_fp32_without_native_bf16_even_if_probe_is_fast():
    chosen, reason = P.choose_precision(False, 5.0)
    assert chosen == "32-true"
    assert "no native bf16" in reason


def test_choose_fp32_when_probe_says_bf16_is_slower():
    assert P.choose_precision(True, 0.07)[0] == "32-true"
    assert P.choose_precision(True, 1.0)[0] == "32-true"  # a tie is not worth bf16
    assert P.choose_precision(True, None)[0] == "32-true"  # unmeasured


def test_choose_bf16_when_both_say_yes():
    chosen, reason = P.choose_precision(True, 1.8)
    assert chosen == "bf16-mixed"
    assert "1.80" in reason


@pytest.mark.parametrize("capability, flags, native", [
    ("AVX2", (), False), ("AVX512", (), False), ("AVX512", ("avx512_bf16",), True),
    ("AVX512", ("amx_bf16",), True), ("AMX_BF16", (), True)])
def test_cpu_info_native_bf16_from_capability_and_flags(capability, flags, native):
    assert P.CpuInfo("cpu", capability, flags).native_bf16 is native


def _fake_cpu(monkeypatch, native: bool):
    info = P.CpuInfo("Test CPU", "AVX512" if native else "AVX2",
                     ("amx_bf16",) if native else ())
    monkeypatch.setattr(P, "cpu_info", lambda: info)
    monkeypatch.setattr(P, "_cuda_wanted", lambda accelerator: False)


def test_resolve_auto_never_probes_without_native_bf16(monkeypatch):
    _fake_cpu(monkeypatch, native=False)

    def probe():
        raise AssertionError("the probe must not run on a CPU that would emulate bf16")

    choice = P.resolve_precision("auto", "cpu", probe=probe)
    assert choice.precision == "32-true" and not choice.bf16
    assert choice.to_dict()["cpu"]["capability"] == "AVX2"


def test_resolve_auto_follows_the_probe(monkeypatch):
    _fake_cpu(monkeypatch, native=True)
    slow = P.resolve_precision("auto", "cpu", probe=lambda: {"speedup": 0.6})
    fast = P.resolve_precision("auto", "cpu", probe=lambda: {"speedup": 2.0})
    assert slow.precision == "32-true"
    assert fast.precision == "bf16-mixed" and fast.bf16
    assert fast.to_dict()["probe"] == {"speedup": 2.0}


def test_explicit_bf16_is_kept_but_warns_where_emulated(monkeypatch):
    _fake_cpu(monkeypatch, native=False)
    with pytest.warns(UserWarning, match="emulates"):
        choice = P.resolve_precision("bf16-mixed", "cpu")
    assert choice.precision == "bf16-mixed"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert P.resolve_precision(32, "cpu").precision == "32-true"


def test_normalize_names_the_accepted_values():
    assert P.normalize("fp32") == "32-true" and P.normalize("bf16") == "bf16-mixed"
    with pytest.raises(ValueError, match="precision 'half'"):
        P.normalize("half")


def test_probe_reports_both_precisions_per_op():
    result = P.probe_bf16(repeats=1, tokens=16, d_model=8, channels=2, side=8)
    assert set(result) == {"matmul", "conv3x3", "speedup"}
    assert all(result[k]["fp32_ms"] > 0 and result[k]["bf16_ms"] > 0
               for k in ("matmul", "conv3x3"))


def test_this_machine_resolves_consistently_with_its_flags():
    choice = P.resolve_precision("auto", "cpu")
    if not P.cpu_info().native_bf16:
        assert choice.precision == "32-true"
    assert choice.precision in ("32-true", "bf16-mixed")


def test_trainer_accepts_auto():
    from vlgrasp.langgrasp.lit.trainer import Trainer

    trainer = Trainer(accelerator="cpu", devices=1, logger=False, enable_checkpointing=False,
                      enable_progress_bar=False, max_steps=1)
    assert trainer.precision_choice.requested == "auto"
    assert trainer.precision == trainer.precision_choice.precision
