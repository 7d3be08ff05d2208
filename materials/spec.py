"""Material specs: what a surface is, not how a renderer draws it. Each backend maps these to its own BSDFs."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

from clearstereo.schema import OMIT_DEFAULT

# Booster's material classes (mask_cat.png): opaque matte -> transparent.
BOOSTER_CLASSES = {0: "matte/textured opaque", 1: "glossy opaque", 2: "metal/mirror", 3: "transparent"}
_DEFAULT_CLASS = {"diffuse": 0, "emitter": 0, "plastic": 1, "conductor": 2, "dielectric": 3}

RGB = tuple[float, float, float]
PLASTIC_IOR = 1.49  # the dielectric coat of a plastic (acrylic/polystyrene-like), in every backend
MATERIAL_KINDS = tuple(_DEFAULT_CLASS)
TEXTURE_KINDS = (
    "checker", "stripes", "noise", "image", "wood", "marble", "tiles", "brick", "fabric", "plaster", "paper",
    "granite", "label", "cover", "spine", "carton",
)  # fmt: skip
PRINT_KINDS = ("label", "cover", "spine", "carton")  # printed graphics: text in Pillow's font, logos, barcodes


@dataclass
class Texture:
    """A procedural or image texture, regenerated bit-identically from these fields by `texture_image`."""

    kind: Literal[TEXTURE_KINDS]  # the choices, from the one list of kinds above
    colors: tuple[RGB, RGB] = ((0.05, 0.05, 0.05), (0.8, 0.8, 0.8))  # linear RGB; the pattern blends the two
    scale: float = 8.0  # pattern periods across the texture image
    seed: int = 0  # noise and the procedural families (wood, marble, tiles, ...)
    angle: float = 0.0  # stripes only, degrees
    path: str | None = None  # image only: an image file, or a glTF/GLB file holding the image (`image`)
    resolution: int = 256
    # Printed kinds: the width/height of the surface the image is laid on (a label's circumference over its
    # height), so the print keeps its proportions; and the words printed (drawn at sampling, recorded).
    aspect: float = field(default=1.0, metadata=OMIT_DEFAULT)
    text: list[str] | None = field(default=None, metadata=OMIT_DEFAULT)
    # Image kind: which image of the glTF file at `path` (its `images` index); and a linear factor the image is
    # multiplied by (glTF's baseColorFactor).
    image: int | None = field(default=None, metadata=OMIT_DEFAULT)
    factor: RGB = field(default=(1.0, 1.0, 1.0), metadata=OMIT_DEFAULT)

    def __post_init__(self):
        if self.kind not in TEXTURE_KINDS:
            raise ValueError(f"kind: unknown texture kind {self.kind!r} (known: {', '.join(TEXTURE_KINDS)})")
        if self.kind == "image" and not self.path:
            raise ValueError("texture.path: required for an image texture")
        if self.resolution < 2 or self.scale <= 0:
            raise ValueError("texture: resolution must be >= 2 and scale > 0")
        if self.image is not None and (self.kind != "image" or self.image < 0):
            raise ValueError(f"texture.image: an index >= 0 into a glTF file's images, for an image texture (got {self.image})")
        if not 0.02 <= self.aspect <= 50:
            raise ValueError(f"texture.aspect: expected 0.02..50, got {self.aspect}")


ROUGHNESS_KINDS = (
    "brushed", "scratched", "smudged", "fingerprints", "dust", "water_spots", "etched_band", "frosted_heart", "etched_logo", "image",
)  # fmt: skip


# Marks a camera sees on glass (scene.materials.marks_prob draws one per glass or clear plastic object).
GLASS_MARKS = ("smudged", "fingerprints", "dust", "water_spots", "etched_band", "frosted_heart", "etched_logo")


@dataclass
class RoughnessMap:
    """Roughness that varies over a surface: brushed streaks along u, scratches, smudges, fingerprints, dust, dried
    water spots, or etching and frosting (a band, a heart, a logo). The GGX alpha is the material's `roughness` where the pattern is 0 and `high` where it is 1.
    `image`: a glTF metallic-roughness texture (image `image` of the glTF file at `path`) or an image file
    (`path`, no `image`: a Blender roughness image), whose green channel times `high` (roughnessFactor) is the
    perceptual roughness: alpha = (high * G)^2."""

    kind: Literal[ROUGHNESS_KINDS]
    high: float = 0.3
    scale: float = 4.0  # streaks, scratches or smudges per texture tile
    seed: int = 0
    resolution: int = 256
    path: str | None = field(default=None, metadata=OMIT_DEFAULT)  # image kind: the glTF or image file
    image: int | None = field(default=None, metadata=OMIT_DEFAULT)  # image kind: its images index (glTF)

    def __post_init__(self):
        if self.kind not in ROUGHNESS_KINDS:
            raise ValueError(f"roughness_map.kind: unknown {self.kind!r} (known: {', '.join(ROUGHNESS_KINDS)})")
        if not 0.0 < self.high <= 1.0:
            raise ValueError(f"roughness_map.high: expected 0 < high <= 1, got {self.high}")
        if self.resolution < 2 or self.scale <= 0:
            raise ValueError("roughness_map: resolution must be >= 2 and scale > 0")
        if (self.kind == "image") != (self.path is not None) or (self.image is not None and self.kind != "image"):
            raise ValueError("roughness_map.path/image: an image file (or a glTF file and its image index), for (and only for) kind image")


BUMP_KINDS = ("ripple", "hammered", "orange_peel", "image")


@dataclass
class BumpMap:
    """Small relief as a tangent-space normal map: `ripple` (patterned, shower-screen glass), `hammered`
    (dented metal), `orange_peel` (the fine waviness of paint and glaze), or `image`: a normal map image in the
    OpenGL convention (glTF's and Blender's), image `image` of the glTF file at `path`, or the image file `path`. `strength` scales the slopes (an
    image's x and y, as glTF's normalTexture.scale)."""

    kind: Literal[BUMP_KINDS]
    strength: float = 1.0
    scale: float = 6.0  # features per texture tile
    seed: int = 0
    resolution: int = 256
    path: str | None = field(default=None, metadata=OMIT_DEFAULT)  # image kind: the glTF or image file
    image: int | None = field(default=None, metadata=OMIT_DEFAULT)  # image kind: its images index (glTF)

    def __post_init__(self):
        if self.kind not in BUMP_KINDS:
            raise ValueError(f"bump_map.kind: unknown {self.kind!r} (known: {', '.join(BUMP_KINDS)})")
        if not 0.0 < self.strength <= 5.0:
            raise ValueError(f"bump_map.strength: expected 0 < strength <= 5, got {self.strength}")
        if (self.kind == "image") != (self.path is not None) or (self.image is not None and self.kind != "image"):
            raise ValueError("bump_map.path/image: an image file (or a glTF file and its image index), for (and only for) kind image")
        if self.resolution < 8 or self.scale <= 0:
            raise ValueError("bump_map: resolution must be >= 8 and scale > 0")


ALPHA_FILTERS = ("nearest", "bilinear")


@dataclass
class AlphaMap:
    """Where a surface is there: opacity = factor x the alpha channel of an image (image `image` of the glTF file
    at `path`, or the image file `path`), on the UVs, row 0 at v = 1 like every image of ours. With a `cutoff`
    (glTF's alphaMode MASK) the renderers draw opacity >= cutoff as solid and the rest as nothing; without one
    (a Blender alpha image, glTF's BLEND) they blend by opacity. The labels see a surface where the opacity,
    looked up with `filter` (Cycles' Closest or Linear), is at least the cutoff (0.5 without one): elsewhere the
    ray goes on as if the triangle were not there."""

    path: str
    image: int | None = field(default=None, metadata=OMIT_DEFAULT)
    factor: float = 1.0
    cutoff: float | None = None
    filter: Literal["nearest", "bilinear"] = "bilinear"

    def __post_init__(self):
        if not 0.0 <= self.factor <= 1.0:
            raise ValueError(f"alpha_map.factor: expected 0..1, got {self.factor}")
        if self.cutoff is not None and not 0.0 <= self.cutoff <= 1.0:
            raise ValueError(f"alpha_map.cutoff: expected 0..1, got {self.cutoff}")
        if self.filter not in ALPHA_FILTERS:
            raise ValueError(f"alpha_map.filter: expected one of {', '.join(ALPHA_FILTERS)}, got {self.filter!r}")
        if self.image is not None and self.image < 0:
            raise ValueError(f"alpha_map.image: an index >= 0 into a glTF file's images (got {self.image})")

    @property
    def threshold(self) -> float:
        return 0.5 if self.cutoff is None else self.cutoff


def coat_ior(specular: float) -> float:
    """The index of a plastic's coat whose reflectance at normal incidence is `specular` times PLASTIC_IOR's:
    how Cycles' Principled BSDF applies its Specular IOR Level (and glTF's KHR_materials_specular, a scale of F0)."""
    if specular == 1.0:
        return PLASTIC_IOR
    f0 = min(((PLASTIC_IOR - 1) / (PLASTIC_IOR + 1)) ** 2 * specular, 0.99)
    return min(max((1 + math.sqrt(f0)) / (1 - math.sqrt(f0)), 1.0001), 3.99)


@dataclass
class Medium:
    """A homogeneous participating medium filling a dielectric's inside: milk, cloudy water, a frosted plastic's
    body. Extinction `density` (per metre) splits into scattering (density * albedo) and absorption. A density
    per channel (r, g, b) with albedo 0 is a clear coloured body: green, amber or blue glass, darker where it is
    thicker (Beer-Lambert: exp(-density * path))."""

    albedo: RGB = (0.95, 0.95, 0.95)  # single-scattering albedo
    density: float | RGB = 100.0  # extinction coefficient sigma_t, 1/m (one per channel: absorption only)
    anisotropy: float = 0.0  # Henyey-Greenstein g (0: isotropic; milk is slightly forward-scattering)

    def __post_init__(self):
        if not all(0.0 <= c <= 1.0 for c in self.albedo):
            raise ValueError(f"medium.albedo: expected values in 0..1, got {list(self.albedo)}")
        if self.coloured:
            if not (all(c >= 0 for c in self.density) and max(self.density) > 0):
                raise ValueError(f"medium.density: expected [r, g, b] >= 0, not all 0 (1/m), got {list(self.density)}")
            if any(self.albedo):
                raise ValueError(
                    f"medium.albedo: a density per channel is a clear coloured body, albedo [0, 0, 0] (got {list(self.albedo)})"
                )
        elif not self.density > 0:
            raise ValueError(f"medium.density: expected > 0 (1/m), got {self.density}")
        if not -1.0 < self.anisotropy < 1.0:
            raise ValueError(f"medium.anisotropy: expected -1 < g < 1, got {self.anisotropy}")

    @property
    def opaque(self) -> bool:
        """Booster's rule as we apply it: a body is seen through (class 3) while 1 cm of it lets at least 5 % of
        the light straight through; denser (milk, paint-like liquids) reads as a glossy opaque surface (class 1)."""
        return self.extinction_min * OPAQUE_THICKNESS > -math.log(OPAQUE_TRANSMITTANCE)

    @property
    def coloured(self) -> bool:
        """A density per channel: absorption only, a colour by thickness."""
        return isinstance(self.density, (tuple, list))

    @property
    def extinction_min(self) -> float:
        """The channel that passes most: what decides whether one sees through it."""
        return float(min(self.density)) if self.coloured else float(self.density)


OPAQUE_THICKNESS, OPAQUE_TRANSMITTANCE = 0.01, 0.05  # metres, straight-through share: density > ~300/m


@dataclass
class Material:
    """One surface type.

    kind: diffuse (Lambert), plastic (diffuse base under a dielectric coat), conductor (metal; mirror at
    roughness 0), dielectric (glass/liquid), emitter (area light; `color` is its radiance).
    roughness is the GGX alpha. `booster_class` overrides the class implied by `kind` (and `medium`); the
    behind and layers labels see through a dielectric only while its class is 3.
    """

    kind: Literal[MATERIAL_KINDS]
    color: RGB = (0.8, 0.8, 0.8)  # albedo / metal reflectance / emitted radiance
    texture: Texture | None = None  # replaces `color` for diffuse and plastic
    roughness: float = 0.0
    ior: float = 1.5
    # Dielectric only: the index on the side the normals point to. 1.0 is air; the glass side of a liquid's
    # glass-liquid interface takes the glass's index, so that surface refracts with the relative index.
    ext_ior: float = 1.0
    tint: RGB = (1.0, 1.0, 1.0)  # dielectric transmittance per interface
    medium: Medium | None = None  # dielectric only: what fills its inside (scattering liquids, frosted plastic)
    roughness_map: RoughnessMap | None = None  # conductor and dielectric: roughness varying over the surface
    bump_map: BumpMap | None = None  # relief on the surface (shading only: the geometry and its labels stay)
    booster_class: int | None = None
    # Plastic only: its coat's reflectance at normal incidence relative to PLASTIC_IOR's (see coat_ior).
    specular: float = field(default=1.0, metadata=OMIT_DEFAULT)
    # How much of the surface is there: a constant coverage (0 < alpha < 1: a see-through film, class 3 and seen
    # through by the labels; 0: nothing the labels or the camera see), or a cut-out image (AlphaMap).
    alpha: float = field(default=1.0, metadata=OMIT_DEFAULT)
    alpha_map: AlphaMap | None = field(default=None, metadata=OMIT_DEFAULT)

    def __post_init__(self):
        if self.kind not in MATERIAL_KINDS:
            raise ValueError(f"kind: unknown material kind {self.kind!r} (known: {', '.join(MATERIAL_KINDS)})")
        if not 0.0 <= self.roughness <= 1.0:
            raise ValueError(f"roughness: expected 0..1, got {self.roughness}")
        if not 1.0 < self.ior < 4.0:
            raise ValueError(f"ior: expected 1 < ior < 4, got {self.ior}")
        if not 1.0 <= self.ext_ior < 4.0 or self.ext_ior == self.ior:
            raise ValueError(f"ext_ior: expected 1 <= ext_ior < 4 and != ior, got {self.ext_ior}")
        if self.roughness_map is not None and self.kind not in ("conductor", "dielectric"):
            raise ValueError(f"roughness_map: only metals and dielectrics take one, not a {self.kind}")
        if self.bump_map is not None and self.kind == "emitter":
            raise ValueError("bump_map: an emitter takes none")
        if self.medium is not None and self.kind != "dielectric":
            raise ValueError(f"medium: only a dielectric holds a medium, not a {self.kind}")
        if self.booster_class is not None and self.booster_class not in BOOSTER_CLASSES:
            raise ValueError(f"booster_class: expected 0..3, got {self.booster_class}")
        if not 0.0 <= self.specular <= 10.0 or (self.specular != 1.0 and self.kind != "plastic"):
            raise ValueError(f"specular: a plastic's coat reflectance scale, 0..10 (got {self.specular} on a {self.kind})")
        if not 0.0 <= self.alpha <= 1.0:
            raise ValueError(f"alpha: expected 0..1, got {self.alpha}")
        if self.alpha_map is not None and (self.alpha != 1.0 or self.kind in ("dielectric", "emitter")):
            raise ValueError("alpha_map: takes alpha 1 (its factor holds a constant) and a diffuse, plastic or conductor surface")
        if self.alpha < 1.0 and self.kind in ("dielectric", "emitter"):
            raise ValueError(f"alpha: a {self.kind} is drawn whole (alpha 1), got {self.alpha}")

    @property
    def transparent(self) -> bool:
        """Seen through by the 'behind' and 'layers' ground truth: a class-3 dielectric or film (alpha < 1)."""
        return (self.kind == "dielectric" or self.alpha < 1.0) and material_class(self) == 3


def material_class(m: Material) -> int:
    if m.booster_class is not None:
        return m.booster_class
    if m.medium is not None and m.medium.opaque:
        return 1  # a specular interface over a body one cannot see into
    if m.alpha < 1.0:
        return 3  # a film one sees through (Booster labels such surfaces transparent)
    return _DEFAULT_CLASS[m.kind]
