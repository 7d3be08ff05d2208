"""Running a study: render its data once, train every arm x seed, evaluate every final checkpoint, report.

DIR/
  study_config.json     the study as read (a changed study file in the same folder is refused, naming the field)
  worlds/kitchen.blend  the demo kitchen, where a data entry asks for it
  data/NAME/            each data set the study renders (a clearstereo dataset: resumable, shardable)
  runs/ARM/seedS/       one training run (train's folder layout) and done.json once its last step is saved
  evals/ARM/seedS.json  its evaluation on every held-out set (evaluate --out's format: `compare` reads it)
  study.json, study.md, plots/   the report (study.report), written once every run is evaluated

Everything is checked before anything is written: the study file, every render config, every folder a set
names, every init checkpoint. A killed study resumes where it stopped: finished data, runs and evaluations
are kept, an interrupted run continues from its last checkpoint. `--shard I/N` (or a SLURM array) renders
every N-th sample of each data set and trains every N-th run; a run whose init arm's run belongs to another
shard waits for it, so N machines sharing DIR finish the study together.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from pathlib import Path

from clearstereo.fileio import check_writable_dir, read_json, write_json
from clearstereo.schema import SchemaError, differences, to_dict
from clearstereo.study.config import Arm, StudyConfig, StudyError, arm_seeds, init_arm
from clearstereo.study.engine import Rounds, round_checkpoint
from clearstereo.study.fairness import arm_counts, check_fair
from clearstereo.training.config import split_spec

# What a study's folder holds (the layout above): anything else in --out is someone else's.
STUDY_ENTRIES = frozenset({"study_config.json", "worlds", "data", "runs", "evals", "study.json", "study.md", "plots"})
log = logging.getLogger("clearstereo.study")
POLL_S = 10.0  # how often a shard looks for another shard's data or run
WAIT_LOG_S = 60.0  # how often a waiting shard says what has arrived


@dataclass
class Run:
    arm: Arm
    seed: int
    folder: Path
    steps: int
    parent: Run | None = None  # the run whose final checkpoint this one starts from

    @property
    def name(self) -> str:
        return f"{self.arm.name}/seed{self.seed}"

    @property
    def done_file(self) -> Path:
        return self.folder / "done.json"

    def checkpoint(self) -> Path:
        a = self.arm.adaptive
        if a is not None:  # its last round's
            return round_checkpoint(self.folder, a.rounds - 1, a.steps)
        return self.folder / "checkpoints" / f"model_{self.steps:07d}.pth"


def plan(cfg: StudyConfig, out: Path) -> list[Run]:
    """Every arm x seed, each after the run it starts from (arms in the file's order otherwise)."""
    arms = {a.name: a for a in cfg.arms}
    runs: dict[tuple[str, int], Run] = {}

    def add(arm: Arm) -> None:
        parent_arm = init_arm(arm)
        if parent_arm is not None:
            add(arms[parent_arm])
        for seed in arm_seeds(cfg, arm):
            if (arm.name, seed) in runs:
                continue
            parent = None
            if parent_arm is not None:
                have = arm_seeds(cfg, arms[parent_arm])
                parent = runs[(parent_arm, seed if seed in have else have[0])]
            steps = arm.adaptive.rounds * arm.adaptive.steps if arm.adaptive else arm.steps or cfg.budget.steps
            runs[(arm.name, seed)] = Run(arm, seed, out / "runs" / arm.name / f"seed{seed}", steps, parent)

    for arm in cfg.arms:
        add(arm)
    return list(runs.values())


def shard_runs(runs: list[Run], shard: tuple[int, int]) -> list[Run]:
    return [r for k, r in enumerate(runs) if k % shard[1] == shard[0]]


class Study:
    def __init__(
        self,
        cfg: StudyConfig,
        base: Path,
        out: str | Path,
        progress: bool = True,
        study_file: str | Path = "STUDY.yaml",
        wait_timeout: float | None = None,
        allow_unequal: bool = False,
    ):
        self.cfg, self.base, self.out, self.progress = cfg, base, Path(out), progress
        self.allow_unequal, self.unequal = allow_unequal, []
        self.runs = plan(cfg, self.out)
        self.study_file, self.wait_timeout, self.shard = str(study_file), wait_timeout, (0, 1)
        self.hashes: dict = {}  # {folder: its content hash}, each data set hashed once a process (provenance)

    # --- names to folders ---------------------------------------------------------------------------------
    def data_root(self, name: str) -> Path:
        """A data entry's folder (rendered into DIR/data/NAME, or the entry's path), else a folder path."""
        entry = self.cfg.data.get(name)
        if entry is None:
            p = Path(name).expanduser()
            return p if p.is_absolute() else self.base / p
        return Path(entry.path) if entry.path is not None else self.out / "data" / name

    def resolve(self, spec: str) -> str:
        kind, name, weight = split_spec(spec)
        return f"{kind}={self.data_root(name)}" + ("" if weight is None else f":{weight}")

    def render_config(self, name: str):
        from clearstereo.dataset.config import load_config

        entry = self.cfg.data[name]
        mapping = dict(entry.render)
        if entry.world == "kitchen":
            scene = dict(mapping.get("scene", {}))
            # absolute: the render config resolves relative paths against the study file's folder, not the cwd
            scene["world"] = {**scene.get("world", {}), "blend": str((self.out / "worlds" / "kitchen.blend").resolve())}
            mapping = {"preset": "blend", **mapping, "scene": scene}
        try:
            return load_config(mapping=mapping, sets=entry.set, where=f"data.{name}.render", base=self.base)
        except SchemaError as e:
            raise StudyError(f"data.{name}: {e}" if str(e).startswith("--set") else str(e)) from None

    # --- checks before anything is written ------------------------------------------------------------------
    def check(self) -> None:
        from clearstereo.training.mix import parse_spec
        from clearstereo.training.readers import open_dataset

        check_writable_dir(self.out, "--out")
        saved = self.out / "study_config.json"
        if self.out.is_dir() and not saved.is_file():
            if (self.out / "manifest.json").is_file():
                raise StudyError(f"--out {self.out}: is a clearstereo dataset, not a study's folder: give a new or empty folder")
            foreign = sorted(p.name for p in self.out.iterdir() if p.name not in STUDY_ENTRIES and not p.name.startswith("."))
            if foreign:
                raise StudyError(
                    f"--out {self.out}: holds files that are not a study's ({', '.join(foreign[:3])}"
                    f"{', ...' if len(foreign) > 3 else ''}): give a new or empty folder, or a study's folder to continue"
                )
        if saved.is_file():
            old = read_json(saved)
            diff = differences(old, to_dict(self.cfg))
            if diff:
                raise StudyError(
                    f"{saved}: this folder holds a study made from another study file (differs in: {', '.join(diff)}); "
                    "use the same file to resume, or another --out"
                )
        self.datasets = {name: self.render_config(name) for name, e in self.cfg.data.items() if e.render is not None}
        rendered = {str(self.out / "data" / n) for n, e in self.cfg.data.items() if e.path is None}
        for where, specs in [("evaluate", self.cfg.evaluate)] + [(f"arms.{a.name}.data", a.data) for a in self.cfg.arms]:
            for text in specs:
                spec = parse_spec(self.resolve(text), where)
                if spec.root not in rendered:
                    open_dataset(spec.kind, spec.root)  # a missing folder or layout is one line, now
        for arm in self.cfg.arms:
            if arm.init and not init_arm(arm) and not Path(arm.init).is_file():
                raise StudyError(f"arms.{arm.name}.init: {arm.init}: no such checkpoint file")
        for run in self.runs:  # every training config is built (and so checked) now, and each adaptive generator
            self.train_config(run)
            if run.arm.adaptive is not None:
                Rounds(self, run).base_weights()
        self.counts = arm_counts(self)
        self.unequal = check_fair(self, self.counts, self.allow_unequal)

    def init_checkpoint(self, run: Run) -> str | None:
        return str(run.parent.checkpoint()) if run.parent else run.arm.init

    def train_config(self, run: Run, round: int = 0):
        """The run's training config (an adaptive run's: its round `round`'s)."""
        from clearstereo.training.config import load_train_config

        cfg, b = self.cfg, self.cfg.budget
        sets = list(run.arm.set)
        if b.crop is not None:
            sets.append(f"augment.crop=[{b.crop[0]}, {b.crop[1]}]")
        for name in ("batch_size", "train_iters", "valid_iters"):
            if getattr(b, name) is not None:
                sets.append(f"{name}={getattr(b, name)}")
        init, steps, data = self.init_checkpoint(run), run.steps, [self.resolve(s) for s in run.arm.data]
        if run.arm.adaptive is not None:
            rounds = Rounds(self, run)
            init = str(rounds.checkpoint(round - 1)) if round else init
            steps, data = run.arm.adaptive.steps, data + rounds.data_specs(round)
        path = cfg.train if isinstance(cfg.train, str) else None
        mapping = cfg.train if isinstance(cfg.train, dict) else None
        flags = {"steps": steps, "seed": run.seed, "init": init, "data": data, "val": []}
        try:
            return load_train_config(path, sets, mapping=mapping, where="train", **flags)
        except SchemaError as e:
            raise StudyError(f"arms.{run.arm.name}: {e}") from None

    # --- the work -------------------------------------------------------------------------------------------
    def render_data(self, shard: tuple[int, int]) -> None:
        from clearstereo.dataset.generate import generate

        if any(e.world == "kitchen" for e in self.cfg.data.values()):
            self._build_kitchen()
        for name, e in self.cfg.data.items():
            if e.real is not None:
                from clearstereo.dataset.realpairs import write_pair

                write_pair(e.real, self.out / "data" / name)  # every shard writes it: a few files, each renamed whole
        for name, dcfg in self.datasets.items():
            s = generate(self.out / "data" / name, dcfg, shard=shard, workers=self.cfg.workers, progress=self.progress)
            if s["rendered"]:
                log.info("data %s: rendered %d pairs in %.0f s", name, s["rendered"], s["seconds"])
        for name, dcfg in self.datasets.items():  # every shard trains on whole data sets
            root, n = self.out / "data" / name, dcfg.num_scenes
            self._wait(lambda r=root, k=n: not _missing_samples(r, k), f"data {name}", lambda r=root, k=n: self._data_waits(r, k))

    def _data_waits(self, root: Path, n: int) -> tuple[str, list[int]]:
        missing = _missing_samples(root, n)
        return f"{n - len(missing)} of {n} samples present", sorted({i % self.shard[1] for i in missing})

    def _build_kitchen(self) -> None:
        path = self.out / "worlds" / "kitchen.blend"
        if path.is_file():
            return
        from clearstereo.scenes.worlds.kitchen import build_kitchen

        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(".kitchen.tmp.blend")  # renamed when whole: a killed build is built again
        build_kitchen(tmp)
        tmp.replace(path)

    def train_run(self, run: Run) -> None:
        from clearstereo.training.trainer import train

        if run.done_file.is_file():
            return
        if run.parent is not None:
            k = self.runs.index(run.parent)
            self._wait(
                lambda: run.parent.done_file.is_file(),
                f"run {run.parent.name}",
                lambda: ("not finished", [k % self.shard[1]]),
            )
        t0 = time.perf_counter()

        def train_in(folder: Path, tcfg, what: str) -> dict:
            resume = (folder / "checkpoints" / "trainer_state.pt").is_file()
            log.info("train %s: %d steps from %s%s", what, tcfg.steps, tcfg.init or "random weights", " (resuming)" if resume else "")
            return train(tcfg, folder, resume=resume, progress=self.progress)

        if run.arm.adaptive is None:
            summary = train_in(run.folder, self.train_config(run), run.name)
        else:
            rounds = Rounds(self, run)
            rounds.run_all(lambda r: train_in(rounds.folder(r), self.train_config(run, r), f"{run.name} round {r}"))
            summary = {"checkpoint": str(run.checkpoint()), "steps": run.steps}
        write_json(run.done_file, {"checkpoint": summary["checkpoint"], "steps": summary["steps"], "seconds": time.perf_counter() - t0})

    @staticmethod
    def eval_model(checkpoint: str | Path):
        """(model, device): a checkpoint loaded for evaluation at its validation iterations."""
        from clearstereo.model.checkpoint import load_model
        from clearstereo.model.runtime import pick_device

        device = pick_device("auto")
        model = load_model(checkpoint)
        model.configure(iters=model.iterations.valid)
        return model.to(device).eval(), device

    def probe(self, checkpoint: str | Path, root: Path, families: list[str]) -> dict:
        """A checkpoint's errors on a probe set, split by the generator's factors (study.engine)."""
        import torch

        from clearstereo.study.engine import probe_errors

        model, device = self.eval_model(checkpoint)
        with torch.no_grad():
            return probe_errors(model, root, device, model.iterations.valid, families)

    def evaluate_run(self, run: Run) -> None:

        from clearstereo.training.evaluation.evalset import EvalSet, evaluate_sets
        from clearstereo.training.evaluation.tables import write_results
        from clearstereo.training.mix import parse_spec

        path = self.eval_file(run)
        if path.is_file():
            return
        model, device = self.eval_model(run.checkpoint())
        t0 = time.perf_counter()
        specs = [parse_spec(self.resolve(text), "evaluate", weighted=False) for text in self.cfg.evaluate]
        sets = [EvalSet(spec, resolution=self.cfg.resolution, limit=self.cfg.limit) for spec in specs]
        found = evaluate_sets(model, sets, device, model.iterations.valid, progress=self.progress)
        results = [{**r, "set": text} for r, text in zip(found, self.cfg.evaluate)]
        log.info("evaluate %s: %d sets in %.0f s", run.name, len(results), time.perf_counter() - t0)
        path.parent.mkdir(parents=True, exist_ok=True)
        sets = {text: self.data_root(split_spec(text)[1]) for text in self.cfg.evaluate}
        write_results(results, path, sets, self.hashes)

    def eval_file(self, run: Run) -> Path:
        return self.out / "evals" / run.arm.name / f"seed{run.seed}.json"

    def _wait(self, ready, what: str, state) -> None:
        """Wait for another shard's work, saying what is awaited, which shard makes it and how to run that shard;
        a line a minute with what has arrived; past --wait-timeout a StudyError (one line, exit 2)."""
        if ready():
            return
        have, shards = state()
        commands = "; ".join(f"clearstereo study {self.study_file} --out {self.out} --shard {k}/{self.shard[1]}" for k in shards)
        log.info("waiting for %s (%s), made by shard %s: if it is not running, run %s", what, have, ", ".join(map(str, shards)), commands)
        t0 = last = time.monotonic()
        while not ready():
            now = time.monotonic()
            if self.wait_timeout is not None and now - t0 >= self.wait_timeout:
                have, shards = state()
                raise StudyError(
                    f"waited {self.wait_timeout:g} s for {what} ({have}) from shard {', '.join(map(str, shards))}: "
                    f"run {commands}, then this shard again"
                )
            if now - last >= WAIT_LOG_S:
                last = now
                log.info("still waiting for %s: %s after %.0f min", what, state()[0], (now - t0) / 60)
            time.sleep(POLL_S if self.wait_timeout is None else max(0.05, min(POLL_S, self.wait_timeout / 20)))

    def finished(self) -> bool:
        return all(self.eval_file(r).is_file() for r in self.runs)


def _missing_samples(root: Path, n: int) -> list[int]:
    from clearstereo.dataset.manifest import is_complete
    from clearstereo.sample_format import sample_dir

    return [i for i in range(n) if not is_complete(sample_dir(root, i))]


def run_study(
    path: str | Path,
    out: str | Path,
    shard: tuple[int, int] = (0, 1),
    progress: bool = True,
    wait_timeout: float | None = None,
    allow_unequal: bool = False,
) -> dict:
    """Run (or continue) the study in `path` in folder `out`; returns {"report": the files written or None,
    "runs": this shard's run count, "seconds"}."""
    from clearstereo.study.config import load_study
    from clearstereo.study.report import write_report

    t0 = time.perf_counter()
    cfg, base = load_study(path)
    study = Study(cfg, base, out, progress, study_file=path, wait_timeout=wait_timeout, allow_unequal=allow_unequal)
    study.shard = shard
    study.check()
    study.out.mkdir(parents=True, exist_ok=True)
    write_json(study.out / "study_config.json", to_dict(cfg))
    study.render_data(shard)
    mine = shard_runs(study.runs, shard)
    for run in mine:
        study.train_run(run)
        study.evaluate_run(run)
    report = write_report(study) if study.finished() else None
    if report is None:
        log.info("this shard's %d runs are done; the report is written by the shard that finishes last (or a plain rerun)", len(mine))
    return {"report": report, "runs": len(mine), "seconds": time.perf_counter() - t0}
