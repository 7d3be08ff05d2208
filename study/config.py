"""What a study is: arms (an init, a data mix, a training config) sharing one budget, run over seeds, and the
held-out sets every final checkpoint is evaluated on. Typed, read from YAML/TOML, checked before anything runs.

A data set is named once under `data:` and referred to by name: a folder (`path:`) or a render config that the
study renders once into DIR/data/NAME (`render:` as `clearstereo render --config` reads it, `set:` as `--set`,
`world: kitchen` for the demo kitchen .blend built into DIR/worlds), or a real pair a package ships (`real:
motorcycle`, written into DIR/data/NAME in its benchmark's layout, dataset.realpairs). Arms and evaluations give datasets as the
readers do, KIND=NAME[:WEIGHT], where NAME is such a name or a folder.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from clearstereo.dataset.realpairs import PAIRS
from clearstereo.errors import UserError
from clearstereo.schema import SchemaError, from_dict, read_mapping, resolve_path
from clearstereo.training.config import split_spec


class StudyError(UserError):
    """The study cannot run as asked (a changed study file, unequal arms, missing data or checkpoint)."""


ARM_PREFIX = "arm:"  # init: arm:NAME starts from that arm's final checkpoint (the run of the same seed)
BUDGET_FIELDS = ("steps", "batch_size", "train_iters", "valid_iters")  # + augment.crop


@dataclass
class DataEntry:
    path: str | None = None  # an existing dataset folder, in its reader's published layout
    render: dict[str, Any] | None = None  # a dataset config (render --config's fields), rendered once into DIR/data/NAME
    set: list[str] = field(default_factory=list)  # render --set overrides of that config
    world: Literal["kitchen"] | None = None  # the demo kitchen .blend, built into DIR/worlds, as scene.world.blend
    real: Literal[tuple(PAIRS)] | None = None  # a real pair with ground truth (dataset.realpairs; read as middlebury=NAME)

    def __post_init__(self):
        if sum(x is not None for x in (self.path, self.render, self.real)) != 1:
            raise ValueError("give one of path (a folder), render (a dataset config) or real (a real pair: motorcycle)")
        if self.render is None and (self.set or self.world):
            raise ValueError("set and world go with render, not with path or real")


@dataclass
class Adaptive:
    """Rounds of generated data (study.engine): each round renders `pairs` new pairs from `render` and fine-tunes
    `steps` steps on every round's pairs so far. Rule `proportional` (aimed) first evaluates the current checkpoint
    on a probe set rendered for the purpose and sets the round's family and material weights from its error split
    by them; `redraw` (FoundationStereo's curation) keeps the config's weights, evaluates the current checkpoint on
    the round's pairs and draws a pair anew where its bad-2 is above `threshold`, up to `redraws` times; `uniform`
    keeps the config's weights and pairs (the fair control: the same pairs, steps and scene seeds)."""

    render: dict[str, Any]  # the generator: a dataset config (render --config's fields)
    rounds: int
    pairs: int  # new pairs each round
    steps: int  # fine-tuning steps each round
    rule: Literal["proportional", "uniform", "redraw"] = "proportional"
    probe: int = 8  # probe pairs each round (proportional only; fresh seeds, never a held-out set's)
    threshold: float = 60.0  # redraw: a pair whose bad-2 (% of its first-surface pixels) is above it is drawn anew
    redraws: int = 2  # redraw: at most this many new draws of a pair (its last is kept: every round keeps `pairs`)
    floor: float = 0.2  # of each factor's weight spread evenly over its levels: no level disappears
    factors: list[Literal["families", "materials"]] = field(default_factory=lambda: ["families", "materials"])
    weight: float = 1.0  # the rounds' data beside the arm's `data:` (if any), as a mixture weight
    set: list[str] = field(default_factory=list)  # render --set overrides of `render`

    def __post_init__(self):
        if min(self.rounds, self.pairs, self.steps, self.probe, self.redraws) < 1:
            raise ValueError("rounds, pairs, steps, probe and redraws: expected >= 1")
        if not 0.0 <= self.threshold <= 100.0:
            raise ValueError(f"threshold: expected a bad-2 share in 0..100 (%), got {self.threshold}")
        if not 0.0 <= self.floor <= 1.0 or self.weight <= 0:
            raise ValueError(f"floor: expected 0..1, weight: > 0 (got {self.floor}, {self.weight})")
        if not self.factors:
            raise ValueError("factors: give at least one of families, materials")


@dataclass
class Arm:
    name: str
    data: list[str] = field(default_factory=list)  # KIND=NAME[:WEIGHT]: NAME a data entry or a folder
    init: str | None = None  # a checkpoint file, or arm:NAME (that arm's final checkpoint of the same seed)
    seeds: list[int] | None = None  # default: the study's seeds
    steps: int | None = None  # default: the budget's (the arms compared share it; a pre-training arm may differ)
    set: list[str] = field(default_factory=list)  # this arm's training overrides (train --set), budget fields excepted
    adaptive: Adaptive | None = None  # rounds of generated data (its steps are rounds x steps; `steps` is refused)


@dataclass
class Budget:
    """What every arm shares (only an arm's `steps` may differ, and the report says so)."""

    steps: int
    crop: tuple[int, int] | None = None  # augment.crop (H, W)
    batch_size: int | None = None
    train_iters: int | None = None
    valid_iters: int | None = None


@dataclass
class StudyConfig:
    arms: list[Arm]
    evaluate: list[str]  # KIND=NAME: every final checkpoint is evaluated on each
    control: str  # the arm every other is compared with
    budget: Budget
    train: str | dict[str, Any] | None = None  # the training config every arm starts from: a file or a mapping
    data: dict[str, DataEntry] = field(default_factory=dict)
    seeds: list[int] = field(default_factory=lambda: [0, 1, 2])
    limit: int | None = None  # evaluate only the first N images of each set
    resolution: Literal["full", "half", "quarter"] | None = None  # default: each reader's protocol
    metrics: list[str] = field(default_factory=lambda: ["epe", "bad2"])  # the report's metrics
    regions: list[str] = field(
        default_factory=lambda: ["All", "Trans", "NonTrans", "class*", "first/All", "first/Trans", "first/NonTrans", "behind/Trans"]
    )  # the report's regions (fnmatch patterns), in this order where a set has them
    workers: int = 1  # render processes for the data the study renders

    def __post_init__(self):
        names = [a.name for a in self.arms]
        if len(names) < 2:
            raise ValueError("arms: give at least two arms (a control and one to compare)")
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"arms: the name {dup[0]!r} is used twice")
        if self.control not in names:
            raise ValueError(f"control: {self.control!r} is not an arm (arms: {', '.join(names)})")
        if not self.seeds or len(set(self.seeds)) != len(self.seeds) or min(self.seeds) < 0:
            raise ValueError(f"seeds: expected distinct integers >= 0, got {self.seeds}")
        if not self.evaluate:
            raise ValueError("evaluate: give at least one held-out set (KIND=NAME)")
        if self.workers < 1 or (self.limit is not None and self.limit < 1) or self.budget.steps < 1:
            raise ValueError("workers, limit and budget.steps: expected >= 1")


def arm_seeds(cfg: StudyConfig, arm: Arm) -> list[int]:
    return list(arm.seeds if arm.seeds is not None else cfg.seeds)


def init_arm(arm: Arm) -> str | None:
    return arm.init[len(ARM_PREFIX) :] if arm.init and arm.init.startswith(ARM_PREFIX) else None


def load_study(path: str | Path) -> tuple[StudyConfig, Path]:
    """The study file, checked: fields and types, arm references (no cycles; an init arm runs the seed it is
    asked for, or a single seed that serves all), data names, budget fields arms may not change. Paths in it
    resolve against its folder. Returns (config, that folder)."""
    path = Path(path)
    where = f"{path}:"
    data = read_mapping(path)
    cfg = from_dict(StudyConfig, data, where)
    base = path.resolve().parent
    arms = {a.name: a for a in cfg.arms}
    for i, arm in enumerate(cfg.arms):
        at = f"{path}: arms[{i}] ({arm.name})"
        if not arm.data and arm.adaptive is None:
            raise SchemaError(f"{at}: data: give at least one dataset (KIND=NAME[:WEIGHT]), or adaptive rounds")
        if arm.adaptive is not None and arm.steps is not None:
            raise SchemaError(f"{at}: steps: an adaptive arm's steps are its rounds x steps a round; give adaptive.steps")
        for spec in arm.data:
            _check_spec(spec, f"{at}: data", list(cfg.data), base)
        for item in arm.set:
            key = item.partition("=")[0]
            if key in BUDGET_FIELDS or key in ("augment.crop", "augment", "init", "data", "seed"):
                raise SchemaError(f"{at}: set {item!r}: {key} is the study's to set (budget, init, data, seeds), not an arm's")
        if arm.steps is not None and arm.steps < 1:
            raise SchemaError(f"{at}: steps: expected >= 1, got {arm.steps}")
        if arm.seeds is not None and (not arm.seeds or len(set(arm.seeds)) != len(arm.seeds)):
            raise SchemaError(f"{at}: seeds: expected distinct integers, got {arm.seeds}")
        parent = init_arm(arm)
        if parent is not None:
            if parent not in arms:
                raise SchemaError(f"{at}: init {arm.init!r}: no such arm (arms: {', '.join(arms)})")
            have = arm_seeds(cfg, arms[parent])
            missing = [s for s in arm_seeds(cfg, arm) if s not in have]
            if missing and len(have) != 1:
                raise SchemaError(
                    f"{at}: init {arm.init!r}: that arm runs seeds {have}, not {missing}: give it these seeds or a single one"
                )
        elif arm.init is not None:
            arm.init = resolve_path(arm.init, base)
    for name in arms:  # arm:NAME chains end
        seen, node = [], name
        while node is not None:
            if node in seen:
                raise SchemaError(f"{path}: arms: init chain {' -> '.join([*seen, node])} is a cycle")
            seen.append(node)
            node = init_arm(arms[node])
    for spec in cfg.evaluate:
        _check_spec(spec, f"{path}: evaluate", list(cfg.data), base)
        if split_spec(spec)[2] is not None:
            raise SchemaError(f"{path}: evaluate {spec!r}: a held-out set takes no weight")
    for name, entry in cfg.data.items():
        if entry.path is not None:
            entry.path = resolve_path(entry.path, base)
        if "/" in name or name.startswith("."):
            raise SchemaError(f"{path}: data.{name}: a data name is a plain word (it names DIR/data/{name})")
    if isinstance(cfg.train, str):
        cfg.train = resolve_path(cfg.train, base)
    used = {split_spec(s)[1] for a in cfg.arms for s in a.data} | {split_spec(s)[1] for s in cfg.evaluate}
    for name in cfg.data:
        if name not in used:
            raise SchemaError(f"{path}: data.{name}: no arm or evaluation uses it")
    return cfg, base


def _check_spec(spec: str, where: str, names=(), base: Path | None = None) -> None:
    parts = split_spec(spec)
    if parts is None or not parts[0] or not parts[1]:
        raise SchemaError(f"{where} {spec!r}: expected KIND=NAME[:WEIGHT] (NAME a data entry or a folder)")
    name = parts[1]
    if base is not None and name not in names:
        folder = Path(name).expanduser()
        if not (folder if folder.is_absolute() else base / folder).is_dir():
            import difflib

            close = difflib.get_close_matches(name, list(names), 1)
            hint = f"; did you mean {close[0]}?" if close else ""
            raise SchemaError(
                f"{where} {spec!r}: {name} is not a data set of this study ({', '.join(names) or 'it names none'}) nor a folder{hint}"
            )
