"""What a .blend reads from other files, and the self-contained copy a dataset keeps of it: a linked library's
triangles are the world's and are made local in the copy; an image sequence is the frame it shows (Cycles' at
the scene's frame), read by Mitsuba and packed into the copy; both still load when the user's files are gone."""

from pathlib import Path

import numpy as np
import pytest


def _build(tmp_path):
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    me = bpy.data.meshes.new("cup_mesh")
    me.from_pydata([(0, 0, 0), (0.1, 0, 0), (0, 0.1, 0), (0, 0, 0.1)], [], [(0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3)])
    me.materials.append(bpy.data.materials.new("library_glaze"))
    shelf = bpy.data.collections.new("shelf")
    shelf.objects.link(bpy.data.objects.new("cup", me))
    bpy.context.scene.collection.children.link(shelf)
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "lib.blend"))

    bpy.ops.wm.read_factory_settings(use_empty=True)
    with bpy.data.libraries.load(str(tmp_path / "lib.blend"), link=True, relative=True) as (_, linked):
        linked.collections = ["shelf"]
    for k, x in enumerate((0.0, 0.5)):  # the linked collection instanced twice
        inst = bpy.data.objects.new(f"shelf_{k}", None)
        inst.instance_type, inst.instance_collection, inst.location = "COLLECTION", linked.collections[0], (x, 0.0, 0.8)
        bpy.context.scene.collection.objects.link(inst)
    floor = bpy.data.meshes.new("floor")
    floor.from_pydata([(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)], [], [(0, 1, 2, 3)])
    bpy.context.scene.collection.objects.link(bpy.data.objects.new("floor", floor))
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "room" / "main.blend"))
    return tmp_path / "room" / "main.blend"


def test_linked_library_triangles_and_a_self_contained_copy(tmp_path):
    pytest.importorskip("bpy", reason="Blender's Python module (pip install bpy==5.0.1) is not installed")
    from clearstereo.scenes.worlds.blendfile import packed_copy, read_blend

    (tmp_path / "room").mkdir()
    # the library sits beside the room's folder, linked by a relative path (//../lib.blend)
    main = _build(tmp_path)
    world = read_blend(main)
    assert set(world.groups) == {"library_glaze", "(none)"}
    cups = world.groups["library_glaze"].vertices
    assert len(world.groups["library_glaze"].faces) == 8 and np.isclose(cups[:, 0].max(), 0.6)
    copy = packed_copy(main, tmp_path / "copy" / "main.blend")
    (tmp_path / "lib.blend").unlink()
    moved = read_blend(copy)
    assert np.array_equal(moved.groups["library_glaze"].vertices, cups)
    assert np.array_equal(moved.groups["(none)"].vertices, world.groups["(none)"].vertices)


def test_an_image_sequence_is_the_frame_it_shows(tmp_path):
    pytest.importorskip("bpy", reason="Blender's Python module (pip install bpy==5.0.1) is not installed")
    import bpy
    from PIL import Image

    from clearstereo.materials.blendmat import blend_material
    from clearstereo.scenes.worlds.blendfile import packed_copy, read_blend

    seq = tmp_path / "seq"
    seq.mkdir()
    for k in range(1, 6):  # frame k is grey 40 k
        Image.fromarray(np.full((4, 4, 3), 40 * k, np.uint8)).save(seq / f"tile_{k:04d}.png")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    mat = bpy.data.materials.new("screen")
    nt = mat.node_tree
    tex = nt.nodes.new("ShaderNodeTexImage")
    tex.image = bpy.data.images.load(str(seq / "tile_0001.png"))
    tex.image.source = "SEQUENCE"
    tex.image_user.frame_duration, tex.image_user.frame_start, tex.image_user.frame_offset = 5, 1, 1
    nt.links.new(tex.outputs["Color"], nt.nodes["Principled BSDF"].inputs["Base Color"])
    nt.nodes["Principled BSDF"].inputs["Roughness"].default_value = 0.9
    me = bpy.data.meshes.new("screen")
    me.from_pydata([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)], [], [(0, 1, 2, 3)])
    me.uv_layers.new(name="UVMap")
    me.materials.append(mat)
    bpy.context.scene.collection.objects.link(bpy.data.objects.new("screen", me))
    bpy.context.scene.frame_current = 2  # sequence frame 2, plus the offset 1: tile_0003
    node = tex.name
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "tv.blend"))

    image = read_blend(tmp_path / "tv.blend").materials["screen"]["nodes"][node]["image"]
    assert (Path(image["path"]).name, image["source"], image["sequence"]) == ("tile_0003.png", "FILE", "tile_0001.png")
    m, rec, _ = blend_material("screen", read_blend(tmp_path / "tv.blend").materials["screen"], {}, {}, np.random.default_rng(0))
    assert Path(m.texture.path).name == "tile_0003.png" and rec["translation"] == "as Cycles"
    copy = packed_copy(tmp_path / "tv.blend", tmp_path / "copy" / "tv.blend")
    for f in seq.iterdir():
        f.unlink()
    moved = read_blend(copy).materials["screen"]["nodes"][node]["image"]
    assert moved["packed"] and np.allclose(moved["mean"][:3], 120 / 255, atol=1e-6)  # the frame packed: grey 120
