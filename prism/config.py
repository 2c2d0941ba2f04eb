"""Typed configuration of `prism run`: one dataclass per stage, nested in :class:`RunConfig`.

One precedence rule for every stage: the dataclasses' defaults < the preset < a config file
(``--config FILE``, YAML or JSON, the same nesting) < the command line (``--set stage.field=value``
and the named flags). Presets are built from the dataclasses with :func:`dataclasses.replace`, so a
field has one default, defined once, and ``prism config`` prints every field with its value. An
unknown key or a value of the wrong type fails here, naming it, before any work starts.
"""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field, fields, is_dataclass, replace
from pathlib import Path
from typing import Any

from prism.errors import ConfigError
from prism.il.config import ILConfig
from prism.personalize.loop import PersonalizeConfig
from prism.rl.config import PPOConfig, thread_counts


@dataclass(frozen=True)
class DemosStage:
    """Scripted demonstrations of PickToss (the teleoperated demos of the paper)."""
    n: int = 50
    skill: float = 0.7            # the scripted operator's skill (1: expert); lower adds human-like noise
    num_envs: int = 25


@dataclass(frozen=True)
class AugmentStage:
    """MimicGen-style augmentation of the demos (paper §3.1)."""
    enabled: bool = True
    n: int = 1000


@dataclass(frozen=True)
class ILStage:
    """Behaviour cloning of the GMM-RNN policy (paper §3.1)."""
    train: ILConfig = field(default_factory=lambda: ILConfig(
        epochs=120, eval_every_epochs=30, eval_episodes=100, num_threads=2, lr=1e-3,
        steps_per_epoch=100, min_std=1e-4))
    final_episodes: int = 500


@dataclass(frozen=True)
class RefineStage:
    """PPO refinement of the imitation policy on PickToss (paper §3.2)."""
    ppo: PPOConfig = field(default_factory=lambda: PPOConfig(
        task="PickToss", total_steps=1_500_000, num_envs=256, rollout_len=32, eval_every=20, eval_episodes=100))
    final_episodes: int = 500


@dataclass(frozen=True)
class RunConfig:
    """Everything `prism run` does, stage by stage. ``seed`` seeds every stage (their own ``seed``
    fields follow it: :func:`with_run_seed`)."""
    seed: int = 0
    demos: DemosStage = field(default_factory=DemosStage)
    augment: AugmentStage = field(default_factory=AugmentStage)
    il: ILStage = field(default_factory=ILStage)
    refine: RefineStage = field(default_factory=RefineStage)
    # one candidate per iteration: each fine-tunes from the best so far, so the chain of iterations
    # is what learns; a second candidate halves it for the same wall time (docs/results.md)
    personalize: PersonalizeConfig = field(default_factory=lambda: PersonalizeConfig(
        iterations_per_cycle=5, cycles=2, candidates=1, candidate_steps=524_288, fitness_episodes=200,
        final_episodes=500, workers=1))
    videos: bool = True


def _quick() -> RunConfig:
    """For trying it and for CI: small budgets on a 2-core machine (a smoke test, not a result)."""
    d = RunConfig()
    return replace(
        d,
        augment=replace(d.augment, n=200),
        il=replace(d.il, final_episodes=100,
                   train=replace(d.il.train, epochs=15, eval_every_epochs=15, eval_episodes=50)),
        refine=replace(d.refine, final_episodes=100,
                       ppo=replace(d.refine.ppo, total_steps=65_536, num_envs=128, eval_every=0)),
        personalize=replace(d.personalize, iterations_per_cycle=1, cycles=1, candidates=1, candidate_steps=16_384,
                            fitness_episodes=50, final_episodes=100,
                            ppo={**d.personalize.ppo, "num_envs": 128, "rollout_len": 32}))


PRESETS: dict[str, RunConfig] = {"quick": _quick(), "default": RunConfig()}
# the one spelling `prism run` uses for "give me the default"
DEFAULT_PRESET = "default"


STAGE_SEEDS = (("il", "train", "seed"), ("refine", "ppo", "seed"), ("personalize", "seed"))


def with_run_seed(cfg: RunConfig) -> RunConfig:
    """``cfg`` with every stage's seed set to the run's."""
    return replace(cfg, il=replace(cfg.il, train=replace(cfg.il.train, seed=cfg.seed)),
                   refine=replace(cfg.refine, ppo=replace(cfg.refine.ppo, seed=cfg.seed)),
                   personalize=replace(cfg.personalize, seed=cfg.seed))


def _refuse_stage_seeds(data: dict, where: str) -> None:
    for path in STAGE_SEEDS:
        node = data
        for key in path:
            node = node.get(key) if isinstance(node, dict) else None
        if node is not None:
            raise ConfigError(f"{where}: '{'.'.join(path)}' follows the run's seed; set 'seed' instead")


def preset_config(name: str) -> RunConfig:
    if name not in PRESETS:
        raise ConfigError(f"unknown preset '{name}' (choose one of {', '.join(PRESETS)})")
    return PRESETS[name]


# ------------------------------------------------------------------ overriding fields
def _coerce(value: Any, current: Any, where: str) -> Any:
    """``value`` checked against the type of the field's current value (None: any value)."""
    if current is None or value is None:
        return value
    if isinstance(current, bool):
        if isinstance(value, bool):
            return value
    elif isinstance(current, int):
        if isinstance(value, int) and not isinstance(value, bool):
            return value
    elif isinstance(current, float):
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
    elif isinstance(current, str):
        if isinstance(value, str):
            return value
    elif isinstance(current, (tuple, list)):
        if isinstance(value, (tuple, list)):
            return type(current)(value)
    elif isinstance(current, dict):
        if isinstance(value, dict):
            return {**current, **value}      # a mapping setting (personalize.ppo) merges key by key
    else:
        return value
    raise ConfigError(f"{where}: expected {type(current).__name__}, got {value!r}")


def override(obj, data: dict, where: str = "config", path: str = ""):
    """A copy of dataclass ``obj`` with the fields in the nested mapping ``data`` replaced."""
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: '{path.rstrip('.') or 'the top level'}' must be a mapping, got {data!r}")
    known = {f.name: f for f in fields(obj)}
    changes = {}
    for key, value in data.items():
        if key not in known:
            import difflib
            close = difflib.get_close_matches(str(key), known, n=1)
            hint = f" (did you mean '{path}{close[0]}'?)" if close else ""
            raise ConfigError(f"{where}: unknown setting '{path}{key}'{hint}; "
                              f"{path.rstrip('.') or 'the top level'} has: {', '.join(known)}")
        current = getattr(obj, key)
        if is_dataclass(current):
            changes[key] = override(current, value, where, f"{path}{key}.")
        else:
            changes[key] = _coerce(value, current, f"{where}: '{path}{key}'")
    try:
        return replace(obj, **changes)
    except ConfigError:
        raise
    except Exception as exc:     # a dataclass's own check (e.g. PersonalizeConfig.__post_init__)
        raise ConfigError(f"{where}: {exc}") from exc


def parse_set(items: list[str] | None) -> dict:
    """``["il.train.epochs=5", "videos=false"]`` as a nested mapping (values read as YAML scalars)."""
    import yaml
    out: dict = {}
    for item in items or []:
        key, sep, raw = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"--set {item!r}: expected KEY=VALUE, e.g. --set refine.ppo.total_steps=200000")
        try:
            value = yaml.safe_load(raw) if raw.strip() else ""
        except yaml.YAMLError as exc:
            raise ConfigError(f"--set {item!r}: cannot read the value ({exc})") from exc
        node = out
        parts = key.strip().split(".")
        for p in parts[:-1]:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise ConfigError(f"--set {item!r}: '{p}' is set as a value and as a section")
        node[parts[-1]] = value
    return out


def read_config_file(path: str | Path) -> dict:
    import yaml
    p = Path(path)
    try:
        text = p.read_text()
        data = json.loads(text) if p.suffix == ".json" else yaml.safe_load(text)
    except (OSError, ValueError, yaml.YAMLError) as exc:
        raise ConfigError(f"config file {p}: cannot read it ({exc})") from exc
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"config file {p}: expected a mapping of stages, got {type(data).__name__}")
    data.pop("preset", None)      # a written run config names its preset; the preset is chosen apart
    return data


def resolve_config(preset: str = "default", config_file: str | Path | None = None,
                   sets: list[str] | None = None, *, threads: int | None = None, **flags) -> RunConfig:
    """defaults < preset < ``config_file`` < ``sets`` (``--set``) < ``flags`` (named CLI flags as
    nested mappings, e.g. ``seed=3``; None values are flags not given) < ``threads`` (``--threads``,
    see :func:`with_threads`)."""
    cfg = preset_config(preset)
    if config_file:
        data = read_config_file(config_file)
        _refuse_stage_seeds(data, f"config file {config_file}")
        cfg = override(cfg, data, where=f"config file {config_file}")
    data = parse_set(sets)
    _refuse_stage_seeds(data, "--set")
    cfg = override(cfg, data, where="command line (--set, --<setting>)")
    given = {k: v for k, v in flags.items() if v is not None}
    if given:
        cfg = override(cfg, given, where="command line")
    return with_run_seed(with_threads(cfg, threads))


def with_threads(cfg: RunConfig, threads: int | None) -> RunConfig:
    """``cfg`` with ``--threads N``: the CPU threads every stage uses in all (imitation, refinement,
    the personalization candidates; their env stepping and evaluations follow). A refinement over
    ``processes`` data-parallel ranks gives each rank its share; the candidates trained at once share
    them likewise. Thread counts change how fast a stage runs, not what it trains (the same seeds,
    data and budgets; PPO's float sums can part at the last bits after a few iterations), so a
    resumed run may change them. ``cfg`` itself for None."""
    if threads is None:
        return cfg
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise ConfigError(f"--threads must be a whole number >= 1, got {threads!r}")
    return override(cfg, {"il": {"train": {"num_threads": threads}},
                          "refine": {"ppo": thread_counts(threads, cfg.refine.ppo.processes)},
                          "personalize": {"threads": threads}}, where="--threads")


def to_dict(cfg: RunConfig) -> dict:
    """The config as plain JSON-able data (the form a config file takes)."""
    return json.loads(json.dumps(asdict(cfg), default=list))


def from_dict(data: dict, where: str = "run config") -> RunConfig:
    """A RunConfig from :func:`to_dict`'s form (a stored run's), every key checked."""
    return with_run_seed(override(RunConfig(), data, where=where))


def describe(cfg: RunConfig) -> str:
    """Every field and its value, as YAML (what `prism config` prints)."""
    import yaml
    return yaml.safe_dump(to_dict(cfg), sort_keys=False, default_flow_style=None, width=100)


__all__ = ["RunConfig", "DemosStage", "AugmentStage", "ILStage", "RefineStage", "PRESETS", "preset_config",
           "override", "parse_set", "read_config_file", "resolve_config", "with_threads", "to_dict", "from_dict",
           "describe"]
