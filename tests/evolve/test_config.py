from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import pytest

from evorob.errors import ConfigError
from evorob.evolve.config import Config, parse_overrides, preset
from evorob.evolve.testproblems import DemoConfig


@dataclass(frozen=True)
class Inner:
    rate: float = 0.5
    sizes: tuple[int, ...] = (1, 2)


@dataclass(frozen=True)
class Outer(Config):
    name: str = "x"
    count: int = 3
    flag: bool = False
    mode: Literal["a", "b"] = "a"
    limit: float | None = None
    inner: Inner = field(default_factory=Inner)

    @preset
    def smoke(cls):
        return cls(count=1)


def test_round_trip_through_toml(tmp_path):
    cfg = Outer(name="y", limit=2.5, inner=Inner(rate=0.1, sizes=(3, 4, 5)))
    path = tmp_path / "c.toml"
    cfg.save(path)
    assert Outer.load(path) == cfg
    for name in DemoConfig.presets():
        demo = DemoConfig.from_preset(name)
        demo.save(path)
        assert DemoConfig.load(path) == demo


def test_unknown_key_names_key_and_file(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('name = "z"\n[inner]\nrat = 1.0\n')
    with pytest.raises(ConfigError, match=r"bad\.toml: unknown key inner\.rat"):
        Outer.load(path)


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ('count = "three"\n', "count"),
        ("flag = 1\n", "flag"),
        ('mode = "c"\n', "mode"),
        ('[inner]\nsizes = ["a"]\n', r"inner\.sizes\[0\]"),
        ("inner = 3\n", "inner"),
    ],
)
def test_ill_typed_key_is_named(tmp_path, text, key):
    path = tmp_path / "c.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=key):
        Outer.load(path)


def test_bad_toml_and_missing_file(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text("count = = 3\n")
    with pytest.raises(ConfigError, match=r"c\.toml"):
        Outer.load(path)
    with pytest.raises(ConfigError, match="cannot read"):
        Outer.load(tmp_path / "none.toml")


def test_overrides():
    cfg = Outer().with_overrides(["count=7", "inner.rate=0.25", "name=hello", "limit=1"])
    assert cfg.count == 7 and cfg.inner.rate == 0.25 and cfg.name == "hello"
    assert cfg.limit == 1.0
    assert parse_overrides(["a.b=true", "c=[1, 2]"]) == {"a": {"b": True}, "c": [1, 2]}
    with pytest.raises(ConfigError, match="key=value"):
        parse_overrides(["count"])
    with pytest.raises(ConfigError, match="unknown key nope"):
        Outer().with_overrides(["nope=1"])


def test_presets_and_validation():
    assert Outer.presets() == ["smoke"]
    assert Outer.from_preset("smoke").count == 1
    with pytest.raises(ConfigError, match="unknown preset 'paper'"):
        Outer.from_preset("paper")
    with pytest.raises(ConfigError, match="dimensions"):
        DemoConfig().with_overrides(["dimensions=0"])


# Declared field ranges ---------------------------------------------------------


@dataclass(frozen=True)
class Rates:
    p: float = field(default=0.5, metadata={"ge": 0, "le": 1})
    sizes: tuple[int, ...] = field(default=(1, 2), metadata={"ge": 1})


@dataclass(frozen=True)
class Ranged(Config):
    count: int = field(default=3, metadata={"ge": 1})
    sigma: float = field(default=0.1, metadata={"gt": 0, "finite": True})
    below: float = field(default=0.0, metadata={"lt": 1})
    level: int = field(default=2, metadata={"choices": (1, 2, 4)})
    cap: float | None = field(default=None, metadata={"gt": 0})
    elite: int = 0
    rates: Rates = field(default_factory=Rates)

    def validate(self) -> None:
        if self.elite >= self.count:
            raise ConfigError(f"elite: {self.elite} is out of range (accepted: below count)")


@pytest.mark.parametrize(
    ("override", "key", "accepted"),
    [
        ("count=0", "count: 0", ">= 1"),
        ("sigma=0", "sigma: 0.0", "> 0 and finite"),
        ("sigma=nan", "sigma: nan", "> 0 and finite"),
        ("sigma=inf", "sigma: inf", "> 0 and finite"),
        ("below=1", "below: 1.0", "< 1"),
        ("below=nan", "below: nan", "< 1"),
        ("level=3", "level: 3", "one of 1, 2, 4"),
        ("cap=-1", "cap: -1.0", "> 0"),
        ("rates.p=1.5", "rates.p: 1.5", "in [0, 1]"),
        ("rates.sizes=[1, 0]", "rates.sizes[1]: 0", ">= 1"),
    ],
)
def test_declared_ranges_name_the_dotted_key_the_value_and_what_is_accepted(
    override, key, accepted
):
    with pytest.raises(ConfigError) as exc:
        Ranged().with_overrides([override])
    message = str(exc.value)
    assert message.startswith(key), message
    assert f"(accepted: {accepted})" in message


def test_ranges_are_checked_on_construction_load_and_build(tmp_path):
    with pytest.raises(ConfigError, match=r"^count: 0 is out of range"):
        Ranged(count=0)
    with pytest.raises(ConfigError, match=r"^rates\.p: 2\.0 is out of range"):
        Ranged(rates=Rates(p=2.0))
    path = tmp_path / "c.toml"
    path.write_text("[rates]\np = -0.5\n")
    with pytest.raises(ConfigError, match=r"c\.toml: rates\.p: -0\.5 is out of range"):
        Ranged.load(path)
    with pytest.raises(ConfigError, match=r"^--set: sigma: -1\.0"):
        DemoConfig.build("smoke", overrides=["sigma=-1"])


def test_values_in_range_pass_and_none_is_not_checked():
    cfg = Ranged().with_overrides(["count=1", "sigma=1e9", "below=0.99", "level=4"])
    assert (cfg.count, cfg.level, cfg.cap) == (1, 4, None)
    assert Ranged().with_overrides(["rates.p=0", "rates.p=1"]).rates.p == 1.0


def test_validate_is_the_cross_field_hook():
    assert Ranged(count=5, elite=4).elite == 4
    with pytest.raises(ConfigError, match=r"^elite: 3 is out of range"):
        Ranged(count=3, elite=3)
    with pytest.raises(ConfigError, match="elitism: 40 is out of range"):
        DemoConfig.from_preset("smoke").replace({"elitism": 40})


@dataclass(frozen=True)
class OwnChecks(Config):
    """A subclass with its own __post_init__ still gets the range checks first."""

    count: int = field(default=3, metadata={"ge": 1})
    seen: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        if self.count > 10:
            raise ConfigError(f"count: {self.count} is too many")


def test_a_subclass_post_init_runs_after_the_ranges():
    with pytest.raises(ConfigError, match="out of range"):
        OwnChecks(count=0)
    with pytest.raises(ConfigError, match="too many"):
        OwnChecks(count=11)


def test_describe_rules():
    from evorob.evolve.config import describe_rules

    assert describe_rules({"ge": 0, "le": 1}) == "in [0, 1]"
    assert describe_rules({"gt": 0, "lt": 1}) == "in (0, 1)"
    assert describe_rules({"gt": 0, "finite": True}) == "> 0 and finite"
    assert describe_rules({"finite": True}) == "finite"
    assert describe_rules({"choices": ("a", "b")}) == "one of 'a', 'b'"
