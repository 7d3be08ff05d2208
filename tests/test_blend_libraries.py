"""A .blend that links from another .blend (a library): its linked triangles are the world's, and the copy a
dataset keeps is self-contained (the library made local), so it still loads when the library is gone."""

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
    from clearstereo.scenes.blendfile import packed_copy, read_blend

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
