"""String dispatch never falls through: every unknown name is an error naming the known ones; backend options
are typed and the Mitsuba variant belongs to its backend instance."""

import numpy as np
import pytest

from clearstereo.errors import UserError
from clearstereo.materials.spec import Material, Texture
from clearstereo.render.backends import BlenderOptions, MitsubaOptions, backend_options, make_backend
from clearstereo.scenes.objects import family_rand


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
        family_rand(np.random.default_rng(0), "teapot")
    with pytest.raises(ValueError, match="unknown material kind 'velvet' .*dielectric"):
        Material(kind="velvet")
    with pytest.raises(ValueError, match="unknown texture kind 'plaid' .*checker"):
        Texture(kind="plaid")


def test_unknown_dataset_kind_and_protocol_are_errors(tmp_path):
    from clearstereo.training.datasets import LayoutError, open_dataset
    from clearstereo.training.evaluate import regions

    with pytest.raises(LayoutError, match="unknown .*available: .*booster"):
        open_dataset("flickr", str(tmp_path))
    with pytest.raises(LayoutError, match="unknown variant"):
        open_dataset("clearstereo-sideways", str(tmp_path))
    s = {"disp": np.ones((2, 2), np.float32), "valid": np.ones((2, 2), bool)}
    with pytest.raises(ValueError, match="no evaluation protocol for dataset kind 'flickr'"):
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

    from clearstereo.scenes.scene import Shape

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
