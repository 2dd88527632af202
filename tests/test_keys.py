"""The key lists are derived from the schemas: a key added to a schema is carried everywhere,
or one of these tests fails."""

from __future__ import annotations

import dataclasses

import pytest

from brsbench.config import (BATCH_WIDE, OPTIONAL, GenerateConfig, RecordingConfig,
                             SimulateConfig, SystemConfig, _num)
from brsbench.datasets import write
from brsbench.datasets.sweep import RANDOMIZABLE
from brsbench.generator.simulate import CASE_KEYS


def _names(cls) -> set[str]:
    return {f.name for f in dataclasses.fields(cls)}


def test_simulate_and_generate_inherit_the_shared_keys():
    for cls in (SimulateConfig, GenerateConfig):
        assert issubclass(cls, RecordingConfig) and issubclass(cls, SystemConfig)
    # the historical command-line names stay
    assert _names(RecordingConfig) == {"duration_s", "settle_s", "sample_rate_hz", "oversample",
                                       "channels"}
    assert _names(SystemConfig) == {"rotor", "integrator", "sensor", "defect_model",
                                    "measurement"}


def test_every_simulate_key_is_a_case_key_or_carried_by_simulate_kwargs():
    carried = set(write.simulate_kwargs(GenerateConfig()))
    for name in _names(SimulateConfig):
        assert (name in CASE_KEYS) or (name in carried), name
    # the shared keys are carried from the dataset, every one of them
    assert _names(RecordingConfig) | _names(SystemConfig) <= carried
    # and only a batch-wide group is not per case
    assert {n for n in _names(SystemConfig) if n not in CASE_KEYS} == {
        f.name for f in dataclasses.fields(SystemConfig) if f.metadata.get(BATCH_WIDE)}


def test_simulate_kwargs_values_are_the_datasets():
    cfg = write.to_generate_config(duration_s=0.5, channels=["acc_y4"], oversample=2)
    kw = write.simulate_kwargs(cfg)
    for name in _names(RecordingConfig) | _names(SystemConfig):
        assert kw[name] == getattr(cfg, name)
    assert kw["snr_db"] == float("inf")


def test_randomizable_groups_have_every_float_reachable():
    """Every per-case option group is randomisable, and each real-valued key under it names
    a valid randomize key (sweep's own check accepts it)."""
    from brsbench.datasets.sweep import _field

    assert set(RANDOMIZABLE) == {n for n in _names(SystemConfig) if n in CASE_KEYS}
    cfg = GenerateConfig()
    n = 0
    for group in RANDOMIZABLE:
        obj = getattr(cfg, group)
        for f in dataclasses.fields(obj):
            rng = f.metadata.get("range")
            value = getattr(obj, f.name)
            if rng is None or rng.integer or not isinstance(value, float):
                continue
            _field(cfg, f"{group}.{f.name}", "randomize[0]")  # raises if refused
            n += 1
    assert n > 10


def test_a_new_recording_key_is_carried():
    """A field added to the shared recording schema reaches simulate_kwargs with no list to
    edit."""
    Extra = dataclasses.make_dataclass(
        "Extra", [("pre_trigger_s", float, _num(0.0, 0.0, 1.0, unit="s"))],
        bases=(RecordingConfig,))
    Gen = dataclasses.make_dataclass("Gen", [], bases=(GenerateConfig, Extra))
    cfg = Gen()
    orig = write.RecordingConfig
    try:
        write.RecordingConfig = Extra
        assert "pre_trigger_s" in write.simulate_kwargs(cfg)
    finally:
        write.RecordingConfig = orig


def test_default_hash_is_pinned():
    """The hash of the default config: a key added to GenerateConfig (or a group under it)
    moves it unless marked OPTIONAL, which would silently rename every existing dataset."""
    assert write.dataset_hash(GenerateConfig()) == "2eab22ad3160e95c"


@pytest.mark.parametrize("optional", [True, False])
def test_an_added_key_keeps_the_hash_only_when_optional(optional):
    meta = {OPTIONAL: True} if optional else {}
    Gen = dataclasses.make_dataclass(
        "Gen", [("new_knob", float, dataclasses.field(default=1.0, metadata=meta))],
        bases=(GenerateConfig,))
    before = write.dataset_hash(GenerateConfig())
    orig_keys, orig_default = write._OPTIONAL_KEYS, write._DEFAULT
    try:
        write._OPTIONAL_KEYS = write.optional_keys(Gen)
        write._DEFAULT = Gen()
        same = write.dataset_hash(Gen()) == before
        assert same is optional
        # and away from its default the key always enters the hash
        assert write.dataset_hash(Gen(new_knob=2.0)) != before
    finally:
        write._OPTIONAL_KEYS, write._DEFAULT = orig_keys, orig_default
