"""Every object family `objects.families` may weight, registered where its sampler is defined: `@family(name,
...)` above a sampler of compound objects, `@one_part(name, role, ...)` above a shape sampler. The config,
the layouts, `check`, the CLI and the registry test read `FAMILIES`.

A sampler is `(rng, *the ObjectConfig fields it reads) -> (kind, parts)`: the object's kind (its name in the
scene) and its `Part`s, each with its family and material role. The registry belongs to the scene's
description (the config checks its weights against it) and its samplers to the layers above, which register
themselves: the scenes package imports them (clearstereo/scenes/__init__.py) and hands their order down
(`FAMILIES.seal`), so no module here names one above it. On first read after that, the modules of the
`clearstereo.families` entry points of the user's own packages (clearstereo.plugins) are imported, and their
families follow the built-in ones.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass

from clearstereo import plugins
from clearstereo.scenes.description.scene import Shape


@dataclass
class Part:
    """One part of a sampled object, in the object's frame; the builder draws its material."""

    suffix: str  # appended to the object's name
    family: str  # recorded in scene.json: glassware, liquid, cap, label, mug, kitchenware
    shape: Shape
    role: str  # material role (scene.materials.<role> weights)
    outside_of: int | None = None  # index of an earlier part whose (dielectric) index is this part's ext_ior
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)  # translation in the object's frame
    body: int | None = None  # index of an earlier part whose material this one shares (another face of one liquid)
    distinct_from: int | None = None  # an earlier part whose template this one's must differ from (no oil on oil)
    template: str | None = None  # a material template by name instead of the role's weights (a lemon's peel)
    aspect: float | None = None  # a printed material: the width/height of the surface it covers (Texture.aspect)
    layout: str | None = None  # a printed material shared with `body`, laid out as this print kind (a book's spine)
    rotation: tuple | None = None  # 3x3 rotation in the object's frame, applied before `offset`
    material: object | None = None  # a materials.spec.Material of its own (a glTF asset's), not drawn by role


@dataclass(frozen=True)
class Family:
    name: str
    sample: Callable  # (rng, *the `reads` fields of cfg.objects) -> (kind, parts)
    module: str  # where it is registered (a provider the scenes package imports, or a plugin's module)
    reads: tuple[str, ...] = ()  # the ObjectConfig fields the sampler takes after rng
    role: str | None = None  # a one-part family: its material role
    glass: bool = False  # rooms place it first, in the cluster the rig frames (objects.glass_count of them)
    occluder: bool = False  # may stand between the room's camera and the objects (objects.occluder_prob)
    lying_prob: float = 0.0  # tabletop: chance that a cylinder of this family lies on its side
    # The user's folder it draws from (a field of ObjectConfig, read by the sampler): required while the family
    # has a weight, refused while it has none, and its files checked by `check` (raises ValueError) before any
    # sample.
    folder: str | None = None
    check: Callable[[str], None] | None = None
    # (section, parts -> dict): what scene.info[section] records of each kind placed
    record: tuple[str, Callable[[list], dict]] | None = None
    # rooms place their share of it right after the glass, where the camera sees the main support, before
    # the clutter fills the view
    early: bool = False

    def draw(self, rng, cfg) -> tuple[str, list[Part]]:
        return self.sample(rng, *(getattr(cfg.objects, field) for field in self.reads))


class _Registry(Mapping):
    """name -> Family: the built-in ones once the scenes package has imported their modules and sealed the
    registry with their order (`seal`), then, on first read, the plugins'."""

    def __init__(self):
        self._families: dict[str, Family] = {}
        self.providers: tuple[str, ...] | None = None  # the modules that register built-in families, in order
        self._loaded = False

    def add(self, family: Family) -> None:
        if self.providers is not None and family.module not in self.providers and plugins.of_module(family.module) is None:
            raise ValueError(
                f"object family {family.name!r}: registered in {family.module}, which neither the scenes package's "
                "providers (clearstereo/scenes/__init__.py) nor a package's clearstereo.families entry point "
                "names (declare the module as one in your package's pyproject.toml)"
            )
        if family.name in self._families:
            first = self._families[family.name].module
            raise ValueError(f"object family {family.name!r} is registered twice (first in {first}, again in {family.module})")
        self._families[family.name] = family

    def seal(self, providers: tuple[str, ...]) -> None:
        """The built-in families are registered: `providers`, the modules that did, in the order FAMILIES lists
        them (a room draws its occluder by index among them; within a module, the order of definition). A family
        registered elsewhere would be missing from a process that does not import its module: refused."""
        stray = sorted({f.module for f in self._families.values()} - set(providers))
        if stray:
            raise ValueError(f"object families registered in {', '.join(stray)}, which the scenes package does not name")
        self.providers = tuple(providers)
        self._families = dict(sorted(self._families.items(), key=lambda item: self.providers.index(item[1].module)))

    def _all(self) -> dict[str, Family]:
        if self.providers is not None and not self._loaded:
            self._loaded = True
            found = plugins.plugins("clearstereo.families")
            for p in found:
                p.load()
            # the built-in order first, then the plugins': a room's draws by index among the built-in families
            # are the same with plugins installed
            self._families = dict(sorted(self._families.items(), key=lambda item: self.rank(item[1].module, found)))
        return self._families

    def rank(self, module: str, found) -> int:
        if module in self.providers:
            return self.providers.index(module)
        return len(self.providers) + found.index(plugins.of_module(module))

    def plugin(self, name: str) -> plugins.Plugin | None:
        """The plugin that registered family `name`; None for a built-in one."""
        return plugins.of_module(self[name].module)

    def __getitem__(self, name: str) -> Family:
        return self._all()[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._all())

    def __len__(self) -> int:
        return len(self._all())


FAMILIES = _Registry()


def family(name: str, *, reads: tuple[str, ...] = (), **rules) -> Callable:
    """Registers the decorated sampler `(rng, *reads) -> (kind, parts)` as the family `name` (rules: the
    fields of `Family`)."""

    def register(sample: Callable) -> Callable:
        _add(name, sample, sample.__module__, reads, rules)
        return sample

    return register


def one_part(name: str, role: str, **rules) -> Callable:
    """Registers the decorated shape sampler `(rng[, its folder]) -> (kind, Shape)` as the family `name` of
    one-part objects in `role`'s material."""

    def register(shape_rand: Callable) -> Callable:
        def sample(rng, *reads) -> tuple[str, list[Part]]:
            kind, shape = shape_rand(rng, *reads)
            return kind, [Part("", name, shape, role)]

        _add(name, sample, shape_rand.__module__, (), dict(rules, role=role))
        return shape_rand

    return register


def _add(name: str, sample: Callable, module: str, reads: tuple[str, ...], rules: dict) -> None:
    folder = rules.get("folder")  # a family with a folder reads it first
    FAMILIES.add(Family(name, sample, module, ((folder,) if folder else ()) + tuple(reads), **rules))


def glass_families() -> frozenset[str]:
    return frozenset(f for f, family in FAMILIES.items() if family.glass)


def early_families() -> tuple[str, ...]:
    return tuple(f for f, family in FAMILIES.items() if family.early)


def occluder_families() -> tuple[str, ...]:
    """In registration order (a room draws one by index)."""
    return tuple(f for f, family in FAMILIES.items() if family.occluder)
