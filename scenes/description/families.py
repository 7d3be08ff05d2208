"""Every object family `objects.families` may weight, registered once: how one object is drawn and how the
layouts treat it. A new family is one sampler and one `register` call here; config validation, the layouts,
the CLI and the registry test read `FAMILIES`.

A sampler is `(rng, scene config, family name) -> (kind, parts)`: the object's kind (its name in the scene)
and its parts (`scenes.samplers.vessels.Part`, each with its family and material role). Samplers, folder
checks and records are named "module:function" (clearstereo.registry) and imported when first used: the
registry belongs to the scene's description (the config checks its weights against it), the samplers to the
layers above.
"""

from __future__ import annotations

from dataclasses import dataclass

from clearstereo.registry import resolve


@dataclass(frozen=True)
class Family:
    name: str
    sample: str  # "module:function", the sampler
    glass: bool = False  # rooms place it first, in the cluster the rig frames (objects.glass_count of them)
    occluder: bool = False  # may stand between the room's camera and the objects (objects.occluder_prob)
    lying_prob: float = 0.0  # tabletop: chance that a cylinder of this family lies on its side
    # The user's folder it draws from (a field of scenes.description.config.ObjectConfig): required while the
    # family has a weight, refused while it has none, and its files checked by `check` ("module:function",
    # raises ValueError) before any sample.
    folder: str | None = None
    check: str | None = None
    # (section, "module:function" of parts -> dict): what scene.info[section] records of each kind placed
    record: tuple[str, str] | None = None
    # rooms place their share of it right after the glass, where the camera sees the main support, before
    # the clutter fills the view
    early: bool = False

    def draw(self, rng, cfg) -> tuple[str, list]:
        return resolve(self.sample)(rng, cfg, self.name)

    def check_folder(self, folder: str) -> None:
        resolve(self.check)(folder)

    def record_of(self, parts: list) -> dict:
        return resolve(self.record[1])(parts)


FAMILIES: dict[str, Family] = {}


def register(name: str, sample: str, **rules) -> Family:
    if name in FAMILIES:
        raise ValueError(f"object family {name!r} is registered twice")
    FAMILIES[name] = family = Family(name, sample, **rules)
    return family


SINGLE_PART = "clearstereo.scenes.samplers.vessels:single_part"  # a family of one-part objects (scenes.samplers.objects.family_rand)
# the everyday things (scenes.samplers.everyday.EVERYDAY, in its order), and those that may stand in front of the glass
EVERYDAY = ("mug", "kitchenware", "cutlery", "tableware", "book", "carton", "can", "fruit", "plant", "towel")
EVERYDAY_OCCLUDERS = ("mug", "carton", "can")

register("glassware", SINGLE_PART, glass=True)
register("primitive", SINGLE_PART, lying_prob=0.3)
for _name in ("pane", "mirror"):
    register(_name, SINGLE_PART)
register("mesh", SINGLE_PART, folder="mesh_dir", check="clearstereo.scenes.samplers.objects:check_mesh_files")
register("container", "clearstereo.scenes.samplers.vessels:container_family", glass=True, occluder=True)
for _name in EVERYDAY:
    register(_name, "clearstereo.scenes.samplers.everyday:everyday_family", occluder=_name in EVERYDAY_OCCLUDERS)
register(
    "asset",
    "clearstereo.scenes.worlds.assets:asset_family",  # reads glTF files: only when the family is drawn
    folder="asset_dir",
    check="clearstereo.scenes.worlds.assets:check_assets",
    record=("assets", "clearstereo.scenes.worlds.assets:asset_record"),
    early=True,
)


def glass_families() -> frozenset[str]:
    return frozenset(f for f, family in FAMILIES.items() if family.glass)


def early_families() -> tuple[str, ...]:
    return tuple(f for f, family in FAMILIES.items() if family.early)


def occluder_families() -> tuple[str, ...]:
    """In registration order (a room draws one by index)."""
    return tuple(f for f, family in FAMILIES.items() if family.occluder)
