"""String dispatch never falls through: every unknown name is an error naming the known ones; backend options
are typed and the Mitsuba variant belongs to its backend instance."""

import numpy as np
import pytest

from clearstereo.errors import UserError
from clearstereo.materials.spec import Material, Texture
from clearstereo.render.backends import BlenderOptions, MitsubaOptions, backend_options, make_backend
from clearstereo.scenes.description.config import SceneConfig
from clearstereo.scenes.samplers.placement import object_rand


def test_unknown_backend_and_unknown_option_are_errors():
    with pytest.raises(UserError, match="unknown 'povray' .*known: mitsuba, blender"):
        make_backend("povray")
    with pytest.raises(UserError, match="'mitsuba' does not take option 'threads'"):
        backend_options("mitsuba", spp=4, threads=2)
    with pytest.raises(UserError, match="'blender' does not take option 'variant'"):
        backend_options("blender", variant="llvm_ad_rgb")
    assert backend_options("mitsuba", spp=4) == MitsubaOptions(spp=4)
    assert backend_options("blender", threads=2) == BlenderOptions(threads=2)


def test_unknown_family_material_and_texture_kinds_are_errors():
    with pytest.raises(ValueError, match="unknown family 'teapot' .*glassware"):
        object_rand(np.random.default_rng(0), "teapot", SceneConfig())
    with pytest.raises(ValueError, match="unknown material kind 'velvet' .*dielectric"):
        Material(kind="velvet")
    with pytest.raises(ValueError, match="unknown texture kind 'plaid' .*checker"):
        Texture(kind="plaid")


def test_a_family_registers_beside_its_sampler_once_from_a_module_the_registry_names():
    from clearstereo.scenes.description.families import FAMILIES, family, occluder_families

    def teapot_rand(rng):
        return "teapot", []

    with pytest.raises(ValueError, match="'teapot': registered in test_registry, which neither the scenes package's providers"):
        family("teapot")(teapot_rand)
    teapot_rand.__module__ = FAMILIES.providers[0]
    with pytest.raises(ValueError, match="'glassware' is registered twice"):
        family("glassware")(teapot_rand)
    assert "teapot" not in FAMILIES
    # in the providers' order (as the scenes package hands it down), each module's in its order of definition
    modules = [f.module for f in FAMILIES.values()]
    assert modules == sorted(modules, key=FAMILIES.providers.index) and list(FAMILIES)[:6] == [
        "glassware",
        "primitive",
        "pane",
        "mirror",
        "mesh",
        "container",
    ]
    with pytest.raises(ValueError, match="registered twice"):  # the other registries handed down likewise
        from clearstereo.scenes.description.config import layout

        layout("room")(teapot_rand)
    assert occluder_families() == ("container", "mug", "carton", "can")


def test_unknown_dataset_kind_and_protocol_are_errors(tmp_path):
    from clearstereo.training.evaluation.regions import regions
    from clearstereo.training.readers import LayoutError, open_dataset

    with pytest.raises(LayoutError, match="unknown .*available: .*booster"):
        open_dataset("flickr", str(tmp_path))
    with pytest.raises(LayoutError, match="unknown variant"):
        open_dataset("clearstereo-sideways", str(tmp_path))
    s = {"disp": np.ones((2, 2), np.float32), "valid": np.ones((2, 2), bool)}
    with pytest.raises(LayoutError, match="dataset 'flickr': unknown .*booster"):
        regions("flickr", s)


def test_unknown_stage_is_an_error():
    from clearstereo.schema import SchemaError
    from clearstereo.training.config import load_train_config

    with pytest.raises(SchemaError, match="--set stage=warp: expected one of 'ilf', 'registration', 'fusion', 'end-to-end'"):
        load_train_config(None, ["stage=warp"])


def test_mitsuba_variant_is_scoped_to_its_backend():
    """Building an llvm backend after a scalar one must not change what the scalar one renders with."""
    import mitsuba as mi
    from conftest import facing_camera, make_scene

    from clearstereo.scenes.description.scene import Shape

    if "llvm_ad_rgb" not in mi.variants():
        pytest.skip("no llvm variant in this Mitsuba build")
    scene = make_scene([(Shape("quad", {"size": [6.0, 6.0]}), "matte", facing_camera(4.0))])
    scalar = make_backend("mitsuba", spp=4, variant="scalar_rgb")
    alone = scalar.render(scene, scene.world_meshes(), seed=0)["left"]
    llvm = make_backend("mitsuba", spp=4, variant="llvm_ad_rgb")
    llvm.render(scene, scene.world_meshes(), seed=0)
    again = scalar.render(scene, scene.world_meshes(), seed=0)
    assert scalar.info()["variant"] == "scalar_rgb" and llvm.info()["variant"] == "llvm_ad_rgb"
    assert np.array_equal(again["left"], alone) and mi.variant() == "scalar_rgb"


def _literal(cls, name):
    import typing

    return set(typing.get_args(typing.get_type_hints(cls)[name]))


def test_every_choice_comes_from_its_registry():
    """Each kind is registered once; the config Literals, the CLI's choices and help, the presets and the
    evaluation protocols all name exactly what the registries hold."""
    from clearstereo.cli import build_parser
    from clearstereo.dataset.config import DatasetConfig
    from clearstereo.materials import spec
    from clearstereo.render.backends import BACKENDS
    from clearstereo.scenes.description.config import LAYOUTS, MaterialConfig, SceneConfig
    from clearstereo.scenes.description.families import FAMILIES, glass_families, occluder_families
    from clearstereo.scenes.description.presets import PRESETS
    from clearstereo.scenes.samplers.objects import STRUCTURE_ROLES
    from clearstereo.training.evaluation.evalset import SCALES
    from clearstereo.training.readers import READERS

    assert _literal(DatasetConfig, "backend") == set(BACKENDS)
    assert _literal(SceneConfig, "layout") == set(LAYOUTS) and {p["layout"] for p in PRESETS.values()} <= set(LAYOUTS)
    assert _literal(spec.Material, "kind") == set(spec.MATERIAL_KINDS)
    assert _literal(spec.Texture, "kind") == set(spec.TEXTURE_KINDS)
    assert _literal(spec.RoughnessMap, "kind") == set(spec.ROUGHNESS_KINDS)
    assert _literal(spec.BumpMap, "kind") == set(spec.BUMP_KINDS)
    from clearstereo.materials.library import load_library
    from clearstereo.scenes.samplers.placement import object_rand

    cfg, library = SceneConfig(), load_library([])
    assert glass_families() <= set(FAMILIES) and set(occluder_families()) <= set(FAMILIES)
    for family in {f for f, registered in FAMILIES.items() if not registered.folder}:  # the others read the user's folders
        kind, parts = object_rand(np.random.default_rng(0), family, cfg)
        known = [p.body is not None or (p.template in library if p.template else p.role in MaterialConfig.ROLES) for p in parts]
        assert parts and all(known), (family, [(p.role, p.template) for p in parts])
    roles = set(STRUCTURE_ROLES.values()) | {f.role for f in FAMILIES.values() if f.role}
    assert roles <= set(MaterialConfig.ROLES) | {"light"}
    from clearstereo.training.metrics import NAMES

    for kind, cls in READERS.items():  # each reader declares its own protocol (its regions: All unless it says)
        assert cls.metrics and set(cls.metrics) <= set(NAMES), f"reader {kind}: metrics {cls.metrics} (computed: {NAMES})"
        assert cls.resolution in SCALES, (kind, cls.resolution)
    sub = next(a for a in build_parser()._actions if a.dest == "command").choices
    render = {a.dest: a for a in sub["render"]._actions}
    assert all(name in render["preset"].help for name in PRESETS) and all(name in render["backend"].help for name in BACKENDS)
    for cmd in ("predict", "evaluate"):
        assert "compile" in {a.dest for a in sub[cmd]._actions}
    assert {"device", "amp", "compile"} <= {a.dest for a in sub["train"]._actions}


def test_every_material_kind_has_a_handler_in_each_backend():
    """A kind added to materials.spec without its Mitsuba and Blender handlers fails here (and a handler for a
    kind nobody can write is dead code)."""
    from clearstereo.materials.spec import MATERIAL_KINDS
    from clearstereo.render.backends.blender_shaders import SHADERS
    from clearstereo.render.backends.mitsuba_bsdfs import BSDFS

    assert set(BSDFS) == set(MATERIAL_KINDS)
    assert set(SHADERS) == set(MATERIAL_KINDS)


def test_backend_options_are_the_render_flags_and_config_fields():
    """Each backend's own options (render.backends) are `clearstereo render` flags and dataset config fields of
    the same name and type: a new option is one field of its backend's options class."""
    import dataclasses
    import typing

    from clearstereo.cli import build_parser
    from clearstereo.dataset.config import BACKEND_FIELDS, FLAG_FIELDS, DatasetConfig
    from clearstereo.render.backends import BACKENDS, option_fields

    sub = next(a for a in build_parser()._actions if a.dest == "command").choices
    flags = {a.dest: a for a in sub["render"]._actions}
    config = typing.get_type_hints(DatasetConfig)
    assert set(BACKEND_FIELDS) == {f.name for cls, _ in BACKENDS.values() for f in dataclasses.fields(cls)}
    for name, (f, tp) in option_fields().items():
        assert name in config, f"DatasetConfig has no field {name}"
        if "help" in f.metadata:
            assert FLAG_FIELDS[name] == name and name in flags and flags[name].help == f.metadata["help"]
            if typing.get_origin(tp) is typing.Literal:
                assert tuple(flags[name].choices) == typing.get_args(tp)
                assert set(typing.get_args(tp)) <= {a for t in typing.get_args(config[name]) for a in typing.get_args(t)}
    assert all(k in flags for k in FLAG_FIELDS), "a config flag without its option"


def test_every_backend_states_what_it_pins():
    """A backend's options class names the options a dataset is pinned to as used (PINNED, fields of its own),
    which the manifest compares and `check` groups samples by (what each preset brings it, its handlers and its
    depth: backends/test_conformance.py, for every backend alike)."""
    import dataclasses

    from clearstereo.render.backends import BACKENDS, pinned_options

    for name, (cls, _) in BACKENDS.items():
        assert cls.PINNED and set(cls.PINNED) <= {f.name for f in dataclasses.fields(cls)}, name
        assert pinned_options(name) == cls.PINNED
    assert set(pinned_options()) == {o for cls, _ in BACKENDS.values() for o in cls.PINNED}


def test_every_backend_states_whether_it_draws_a_blend_world_itself():
    """What a backend refuses of a .blend world is its own to say (DRAWS_BLEND_ITSELF on its options class):
    one that draws the world's translation refuses what the translation does not hold, naming a backend that
    draws the file itself; one that draws the file refuses nothing."""
    from clearstereo.render.backends import BACKENDS, world_refusal

    refused = ["light 'lamp': radius 0.1 m (soft shadows)"]
    assert any(cls.DRAWS_BLEND_ITSELF for cls, _ in BACKENDS.values())  # somewhere to send the user
    for name, (cls, _) in BACKENDS.items():
        assert isinstance(cls.DRAWS_BLEND_ITSELF, bool), name
        line = world_refusal(name, "room.blend", refused)
        assert world_refusal(name, "room.blend", []) is None
        if cls.DRAWS_BLEND_ITSELF:
            assert line is None, name
        else:
            assert line.startswith("room.blend: ") and refused[0] in line and "--backend blender" in line and "hard edges" in line, line
