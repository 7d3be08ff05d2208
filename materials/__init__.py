"""Renderer-independent material specs, the Booster class mapping and procedural textures."""

from clearstereo.materials.spec import BOOSTER_CLASSES, Material, Texture, material_class

__all__ = ["BOOSTER_CLASSES", "Material", "Texture", "material_class"]
