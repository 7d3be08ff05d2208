"""The scene a layout builds up: objects with their own materials (drawn by role from the weight tables, or
from a user's photo textures), emitters, lamps, the environment and the facts recorded in scene.info."""

from __future__ import annotations

import copy
import dataclasses

import numpy as np

from clearstereo.fileio import user_folder_files
from clearstereo.materials import prints
from clearstereo.materials.library import material_rand
from clearstereo.materials.spec import PRINT_KINDS, Material, RoughnessMap, Texture
from clearstereo.scenes.description.config import SceneConfig
from clearstereo.scenes.description.scene import Environment, Light, SceneObject, Shape, material_key, material_template, to_matrix, trs
from clearstereo.scenes.samplers.objects import STRUCTURE_ROLES
from clearstereo.scenes.samplers.placement import part_rotation, pick

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg")
PHOTO_ROLES = ("floor", "wall", "furniture", "background", "clutter")
MARKED_ROLES = ("glass", "vessel", "solid", "plastic")  # the roles of glass and clear plastic objects


class Builder:
    """Accumulates objects and their per-object materials."""

    def __init__(self, cfg: SceneConfig, library: dict[str, dict], rng_materials: np.random.Generator):
        self.cfg, self.library, self.rng = cfg, library, rng_materials
        self.objects: list[SceneObject] = []
        self.materials: dict = {}
        self.info: dict = {}  # layout facts recorded in scene.info
        self.lights: list[Light] = []  # lamps and a sun, where the layout adds them
        self.environment: Environment | None = None  # a layout's own sky (room: the sun's), else _environment's
        self.aim: dict | None = None  # where a key light is aimed from (room: target, eye, size, ceiling)

    def material(self, role: str, template: str | None = None) -> str:
        """A new material of `role` (drawn by the role's weights), or of the named template."""
        m = self.cfg.materials
        if template is not None:
            if template not in self.library:
                raise ValueError(f"material template {template!r}: not in the library (known: {', '.join(sorted(self.library))})")
            material, name = self._marked(
                role, material_rand(self.rng, self.library[template], f"material template {template!r}"), template
            )
            key = material_key(len(self.materials), name)
            self.materials[key] = material
            return key
        if m.texture_dir and role in PHOTO_ROLES and self.rng.random() < m.photo_share:
            files = user_folder_files(m.texture_dir, IMAGE_SUFFIXES, "scene.materials.texture_dir")
            path = files[int(self.rng.integers(len(files)))]
            key = material_key(len(self.materials), "photo")
            self.materials[key] = Material(kind="diffuse", texture=Texture(kind="image", path=str(path.resolve())))
            return key
        weights = getattr(self.cfg.materials, role)
        name = pick(self.rng, weights, f"materials.{role}")
        if name not in self.library:
            raise ValueError(f"materials.{role}.{name}: no such material template (known: {', '.join(sorted(self.library))})")
        material = material_rand(self.rng, self.library[name], f"material template {name!r}")
        material, name = self._marked(role, material, name)
        key = material_key(len(self.materials), name)
        self.materials[key] = material
        return key

    def _marked(self, role: str, material, name: str):
        """With probability materials.marks_prob a clear glass or plastic object gets a mark a camera sees
        (fingerprints, smudges, dust, water spots, etching, frosting) as roughness over its surface, named in its
        key (`clear_glass+fingerprints`) so the material map tells marked glass apart. Shading only: the labels
        see the same surface. No draw at all while marks_prob is 0."""
        m = self.cfg.materials
        if not (m.marks_prob > 0 and role in MARKED_ROLES and material.kind == "dielectric" and material.roughness_map is None):
            return material, name
        if material.medium is not None or material.roughness > 0 or self.rng.random() >= m.marks_prob:  # frosted: no marks
            return material, name
        mark = pick(self.rng, m.marks, "materials.marks")
        etched = mark.startswith(("etched", "frosted"))
        rmap = RoughnessMap(
            kind=mark,
            high=float(self.rng.uniform(0.3, 0.6) if etched else self.rng.uniform(0.06, 0.2)),
            scale=float(self.rng.uniform(1.0, 3.0)),
            seed=int(self.rng.integers(2**31)),
            resolution=512,
        )
        return dataclasses.replace(material, roughness_map=rmap), f"{name}+{mark}"

    def add(self, name: str, family: str, shape: Shape, transform, material: str | None = None, role: str | None = None) -> None:
        self.objects.append(
            SceneObject(
                name=name,
                shape=shape,
                material=material or self.material(role or STRUCTURE_ROLES[family]),
                transform=to_matrix(np.asarray(transform)),
                family=family,
            )
        )

    def add_parts(self, name: str, parts: list, transform) -> None:
        """A compound object: every part in the object's frame. The faces of one liquid share its sampled
        material (`body`); a face against another dielectric part (`outside_of`: a liquid's glass-side face, the
        interface under a floating liquid) gets a copy whose outside index is that part's, and every other face
        sees air."""
        import dataclasses

        from clearstereo.schema import SchemaError

        base: list[str] = []  # each part's own sampled material
        for part in parts:
            if part.body is not None:
                base.append(base[part.body])
                continue
            if part.material is not None:  # the asset file's own material
                base.append(material_key(len(self.materials), "asset"))
                self.materials[base[-1]] = copy.deepcopy(part.material)
                continue
            key = self.material(part.role, part.template)
            if part.distinct_from is not None:  # a floating liquid on its own kind is no interface: draw again
                for _ in range(10):
                    if material_template(key) != material_template(base[part.distinct_from]):
                        break
                    del self.materials[key]
                    key = self.material(part.role)
            base.append(key)
        for k, part in enumerate(parts):
            key = self._printed(base[k], part)
            if part.outside_of is not None and self.materials[base[part.outside_of]].kind == "dielectric":
                outside = self.materials[base[part.outside_of]]
                if outside.ior == self.materials[key].ior:
                    role = parts[part.outside_of].role
                    raise SchemaError(
                        f"scene.materials.{role} and .{part.role}: a {part.role} with the index of the {role} around it "
                        f"({outside.ior}) has no visible interface; give the templates different indices"
                    )
                if part.outside_of > 0 and outside.medium is not None:
                    raise SchemaError(f"scene.materials.{parts[part.outside_of].role}: a floating liquid must be clear (no medium)")
                key = material_key(len(self.materials), f"{material_template(key)}_in_{parts[part.outside_of].role}")
                self.materials[key] = dataclasses.replace(self.materials[base[k]], ext_ior=outside.ior)
            m = np.asarray(transform, dtype=np.float64) @ np.asarray(trs(part.offset, part_rotation(part)))
            self.add(name + part.suffix, part.family, part.shape, m, material=key)

    def _printed(self, key: str, part) -> str:
        """A printed material fitted to this part's surface. A part's own draw is fitted in place (its aspect,
        and the words it prints fixed in its texture, so parts sharing it print the same); a part showing
        another face of a shared print (a book's spine: `layout`) gets a copy under its own key."""
        import dataclasses

        m = self.materials[key]
        tex = m.texture
        if tex is None or tex.kind not in PRINT_KINDS or (part.aspect is None and part.layout is None):
            return key
        text = tex.text if tex.text is not None else prints.words(np.random.default_rng(tex.seed), tex.kind)
        fitted = dataclasses.replace(tex, aspect=part.aspect or tex.aspect, kind=part.layout or tex.kind, text=text)
        if part.layout is None:
            self.materials[key] = dataclasses.replace(m, texture=fitted)
            return key
        new = material_key(len(self.materials), f"{material_template(key)}_{part.layout}")
        self.materials[new] = dataclasses.replace(m, texture=fitted)
        return new

    def emitter(self, name: str, transform, size: float, radiance: float, colour=(1.0, 1.0, 1.0)) -> None:
        key = material_key(len(self.materials), "light")
        self.materials[key] = Material(kind="emitter", color=tuple(radiance * c for c in colour))
        self.add(name, "light", Shape("quad", {"size": [size, size]}), transform, material=key)
