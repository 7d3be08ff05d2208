"""Every object family `objects.families` may weight, registered once: how one object is drawn and how the
layouts treat it. A new family is one sampler and one `register` call here; config validation, the layouts,
the CLI and the registry test read `FAMILIES`.

A sampler is `(rng, scene config) -> (kind, parts)`: the object's kind (its name in the scene) and its parts
(`scenes.vessels.Part`, each with its family and material role).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from clearstereo.scenes import everyday, objects, vessels


@dataclass(frozen=True)
class Family:
    name: str
    sample: Callable
    glass: bool = False  # rooms place it first, in the cluster the rig frames (objects.glass_count of them)
    occluder: bool = False  # may stand between the room's camera and the objects (objects.occluder_prob)
    lying_prob: float = 0.0  # tabletop: chance that a cylinder of this family lies on its side
    # The user's folder it draws from (a field of scenes.config.ObjectConfig): required while the family has a
    # weight, refused while it has none, and its files checked by `check` (raises ValueError) before any sample.
    folder: str | None = None
    check: Callable[[str], None] | None = None
    # (section, parts -> dict): what scene.info[section] records of each kind of it a scene places
    record: tuple[str, Callable[[list], dict]] | None = None
    # rooms place their share of it right after the glass, where the camera sees the main support, before
    # the clutter fills the view
    early: bool = False


FAMILIES: dict[str, Family] = {}


def register(name: str, sample: Callable, **rules) -> Family:
    if name in FAMILIES:
        raise ValueError(f"object family {name!r} is registered twice")
    FAMILIES[name] = family = Family(name, sample, **rules)
    return family


def _single_part(name: str) -> Callable:
    """A family of one-part objects drawn by `objects.family_rand`, in its role's material."""

    def sample(rng, cfg):
        kind, shape = objects.family_rand(rng, name, cfg.objects.mesh_dir)
        return kind, [vessels.Part("", name, shape, objects.FAMILY_ROLES[name])]

    return sample


def _container(rng, cfg):
    o = cfg.objects
    return vessels.container_rand(rng, o.filled_prob, o.capped_prob, o.labelled_prob, o.layered_prob)


def _asset(rng, cfg):
    from clearstereo.scenes.assets import asset_rand  # reads glTF files: only when the family is drawn

    return asset_rand(rng, cfg.objects.asset_dir)


def _asset_record(parts: list) -> dict:
    from clearstereo.scenes.assets import asset_record

    return asset_record(parts)


def _check_assets(folder: str) -> None:
    from clearstereo.scenes.assets import check_assets

    check_assets(folder)


def _check_meshes(folder: str) -> None:
    from clearstereo.scenes.shapes import load_mesh_file

    for f in objects.mesh_files(folder):
        load_mesh_file(str(f))


register("glassware", _single_part("glassware"), glass=True)
register("primitive", _single_part("primitive"), lying_prob=0.3)
for _name in ("pane", "mirror"):
    register(_name, _single_part(_name))
register("mesh", _single_part("mesh"), folder="mesh_dir", check=_check_meshes)
register("container", _container, glass=True, occluder=True)
for _name, _sampler in everyday.EVERYDAY.items():
    register(_name, lambda rng, cfg, s=_sampler: s(rng), occluder=_name in ("mug", "carton", "can"))
register("asset", _asset, folder="asset_dir", check=_check_assets, record=("assets", _asset_record), early=True)


def glass_families() -> frozenset[str]:
    return frozenset(f for f, family in FAMILIES.items() if family.glass)


def early_families() -> tuple[str, ...]:
    return tuple(f for f, family in FAMILIES.items() if family.early)


def occluder_families() -> tuple[str, ...]:
    """In registration order (a room draws one by index)."""
    return tuple(f for f, family in FAMILIES.items() if family.occluder)
