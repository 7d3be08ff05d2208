# Built-in material templates. A number may be given as [lo, hi] (sampled uniformly per object); colours as
# [r, g, b], "random", {min: [r,g,b], max: [r,g,b]} or {choices: [[r,g,b], ...]} (linear RGB).
# A user YAML file in the same format adds or replaces entries; presets weight them by name.
matte:
  kind: diffuse
  color: random
matte_textured:
  kind: diffuse
  texture: {kinds: [checker, stripes, noise], scale: [4, 24], colors: random}
background:  # tables, walls, backdrops: strong texture so stereo has something to match
  kind: diffuse
  texture: {kinds: [noise, checker, noise], scale: [6, 32], colors: random}
glossy_plastic:
  kind: plastic
  color: random
  roughness: [0.0, 0.25]
glossy_textured:
  kind: plastic
  texture: {kinds: [noise, stripes], scale: [4, 16], colors: random}
  roughness: [0.0, 0.2]
brushed_metal:
  kind: conductor
  color: {choices: [[0.91, 0.92, 0.92], [1.0, 0.78, 0.34], [0.95, 0.64, 0.54], [0.55, 0.56, 0.55]]}
  roughness: [0.08, 0.35]
mirror:
  kind: conductor
  color: {min: [0.85, 0.85, 0.85], max: [0.97, 0.97, 0.97]}
  roughness: 0.0
clear_glass:
  kind: dielectric
  ior: [1.45, 1.55]
tinted_glass:
  kind: dielectric
  ior: [1.45, 1.6]
  tint: {min: [0.55, 0.55, 0.55], max: [1.0, 1.0, 1.0]}
crystal:
  kind: dielectric
  ior: [1.7, 1.9]
water:
  kind: dielectric
  ior: 1.33
frosted_glass:
  kind: dielectric
  ior: [1.45, 1.55]
  roughness: [0.08, 0.3]

# --- Indoor materials (the room preset): procedural families with real-world palettes -----------------------
# Palettes are linear RGB of real-world surfaces; {palette, contrast} draws a light colour and darkens it for the
# pattern's dark parts. 2048-pixel textures on 0.4 m tiles (scenes.samplers.room.TILE): 0.2 mm texels.
wood_floor:
  kind: plastic  # varnished boards
  texture: {kinds: [wood], scale: [3, 3], resolution: 2048, colors: {palette: &woods [[0.57, 0.32, 0.13], [0.17, 0.07, 0.03], [0.69, 0.42, 0.21], [0.45, 0.15, 0.06], [0.75, 0.52, 0.26], [0.6, 0.45, 0.26]], contrast: [0.35, 0.55]}}
  roughness: [0.15, 0.4]
wood:  # furniture veneer
  kind: plastic
  texture: {kinds: [wood], scale: [2, 3], resolution: 2048, colors: {palette: *woods, contrast: [0.3, 0.5]}}
  roughness: [0.2, 0.45]
laminate:  # a plain or faintly patterned plastic laminate
  kind: plastic
  texture: {kinds: [granite, plaster], scale: [4, 8], resolution: 2048, colors: {palette: [[0.75, 0.75, 0.73], [0.6, 0.6, 0.6], [0.73, 0.64, 0.48], [0.35, 0.35, 0.36], [0.8, 0.78, 0.74]], contrast: [0.04, 0.12]}}
  roughness: [0.2, 0.4]
melamine:  # white melamine board
  kind: plastic
  texture: {kinds: [plaster], scale: [4, 8], resolution: 2048, colors: {palette: [[0.82, 0.82, 0.8], [0.78, 0.78, 0.76], [0.8, 0.78, 0.72]], contrast: [0.03, 0.07]}}
  roughness: [0.15, 0.35]
marble:
  kind: plastic
  texture: {kinds: [marble], scale: [1, 2], resolution: 2048, colors: {palette: [[0.8, 0.8, 0.78], [0.75, 0.72, 0.66], [0.55, 0.55, 0.55], [0.12, 0.12, 0.12]], contrast: [0.4, 0.75]}}
  roughness: [0.02, 0.2]
stone:  # granite and similar stone
  kind: plastic
  texture: {kinds: [granite], scale: [4, 8], resolution: 2048, colors: {palette: [[0.45, 0.45, 0.44], [0.55, 0.5, 0.43], [0.2, 0.2, 0.21], [0.6, 0.58, 0.55]], contrast: [0.45, 0.7]}}
  roughness: [0.1, 0.35]
tiles:  # glazed tiles and their grout
  kind: plastic
  texture: {kinds: [tiles], scale: [2, 4], resolution: 2048, colors: {palette: [[0.82, 0.82, 0.8], [0.78, 0.74, 0.64], [0.6, 0.6, 0.6], [0.55, 0.65, 0.72], [0.55, 0.62, 0.52]], contrast: [0.25, 0.5]}}
  roughness: [0.05, 0.25]
brick:
  kind: diffuse
  texture: {kinds: [brick], scale: [2, 2], resolution: 2048, colors: [{min: [0.25, 0.24, 0.22], max: [0.45, 0.43, 0.4]}, {min: [0.3, 0.08, 0.04], max: [0.55, 0.2, 0.1]}]}
plaster:  # white, grey or beige plaster
  kind: diffuse
  texture: {kinds: [plaster], scale: [2, 6], resolution: 2048, colors: {palette: [[0.8, 0.8, 0.78], [0.75, 0.73, 0.68], [0.6, 0.6, 0.6], [0.73, 0.64, 0.48], [0.7, 0.68, 0.62]], contrast: [0.08, 0.18]}}
painted:  # pale emulsion paint
  kind: plastic
  texture: {kinds: [plaster], scale: [2, 4], resolution: 2048, colors: {palette: [[0.82, 0.82, 0.8], [0.78, 0.76, 0.7], [0.62, 0.63, 0.62], [0.62, 0.68, 0.74], [0.64, 0.7, 0.6], [0.8, 0.74, 0.56], [0.78, 0.68, 0.62]], contrast: [0.06, 0.14]}}
  roughness: [0.3, 0.6]
  bump_map: {kinds: [orange_peel], strength: [0.2, 0.5], scale: [2, 4], resolution: 1024}
painted_bold:  # a saturated accent wall (rare in the room preset)
  kind: plastic
  texture: {kinds: [plaster], scale: [2, 4], resolution: 2048, colors: {palette: [[0.05, 0.12, 0.3], [0.45, 0.12, 0.05], [0.06, 0.2, 0.1], [0.6, 0.4, 0.05], [0.25, 0.06, 0.12]], contrast: [0.06, 0.14]}}
  roughness: [0.3, 0.6]
ceiling_white:
  kind: diffuse
  texture: {kinds: [plaster], scale: [2, 4], resolution: 2048, colors: {palette: [[0.82, 0.82, 0.8], [0.8, 0.79, 0.75]], contrast: [0.04, 0.08]}}
fabric:
  kind: diffuse
  texture: {kinds: [fabric], scale: [6, 14], colors: [random, random]}
cardboard:
  kind: diffuse
  texture: {kinds: [paper], scale: [2, 4], colors: [{min: [0.02, 0.02, 0.02], max: [0.1, 0.08, 0.06]}, {min: [0.4, 0.28, 0.15], max: [0.7, 0.6, 0.45]}]}
label:  # a printed bottle, jar or can label: brand, product, volume, logo, barcode
  kind: diffuse
  texture: {kinds: [label], resolution: 1024, colors: [{choices: [[0.01, 0.01, 0.01], [0.02, 0.03, 0.1], [0.12, 0.02, 0.01], [0.01, 0.06, 0.02]]}, {choices: [[0.88, 0.87, 0.82], [0.8, 0.72, 0.55], [0.75, 0.82, 0.85], [0.85, 0.8, 0.5], [0.9, 0.9, 0.9]]}]}
ceramic:
  kind: plastic
  color: {choices: [[0.8, 0.8, 0.78], [0.7, 0.15, 0.1], [0.1, 0.2, 0.5], [0.15, 0.15, 0.15], [0.85, 0.7, 0.4]]}
  roughness: [0.0, 0.12]
stainless:
  kind: conductor
  color: {min: [0.6, 0.6, 0.6], max: [0.8, 0.8, 0.8]}
  roughness: [0.05, 0.3]
cap_plastic:
  kind: plastic
  color: random
  roughness: [0.1, 0.4]
pet_plastic:  # PET bottles: a thin clear plastic
  kind: dielectric
  ior: [1.57, 1.58]
  tint: {min: [0.8, 0.9, 0.95], max: [1.0, 1.0, 1.0]}
coloured_glass:  # green, amber and cobalt-blue bottle glass: the colour deepens with the thickness crossed
  kind: dielectric
  ior: [1.5, 1.53]
  medium: {albedo: [0.0, 0.0, 0.0], density: {choices: [[400.0, 80.0, 350.0], [60.0, 250.0, 700.0], [500.0, 250.0, 40.0], [250.0, 60.0, 200.0]]}}
pressed_glass:  # moulded glass whose pattern is finer than a pixel (stippled, hammered): relief as a normal map
  kind: dielectric
  ior: [1.5, 1.53]
  bump_map: {kinds: [hammered, orange_peel], strength: [0.2, 0.5], scale: [12, 30]}
acrylic:  # PMMA: blocks, boxes, display stands
  kind: dielectric
  ior: [1.49, 1.495]
disposable_plastic:  # polystyrene cups and lids: thin, faintly rough from the mould
  kind: dielectric
  ior: [1.58, 1.6]
  roughness: [0.01, 0.05]
window_glass:
  kind: dielectric
  ior: 1.52
# Liquids (inside containers: their glass-side surface takes the glass's IOR as its outside, see scenes.samplers.vessels)
juice:
  kind: dielectric
  ior: [1.34, 1.36]
  tint: {min: [0.85, 0.45, 0.05], max: [1.0, 0.7, 0.2]}
oil:
  kind: dielectric
  ior: [1.46, 1.48]
  tint: {min: [0.85, 0.75, 0.2], max: [0.98, 0.9, 0.45]}
wine:
  kind: dielectric
  ior: [1.34, 1.35]
  tint: {min: [0.35, 0.02, 0.05], max: [0.6, 0.08, 0.12]}
# Scattering media (Medium): a dielectric interface over a homogeneous body. Class by the rule in
# materials.spec.Medium.opaque (README, "Booster classes"): milk is glossy opaque (1), cloudy water transparent (3).
milk:
  kind: dielectric
  ior: 1.35
  medium: {albedo: {min: [0.995, 0.993, 0.985], max: [0.999, 0.998, 0.995]}, density: [1500, 4000], anisotropy: [0.0, 0.3]}
cloudy_water:
  kind: dielectric
  ior: 1.33
  medium: {albedo: {min: [0.85, 0.88, 0.9], max: [0.97, 0.98, 0.99]}, density: [10, 60], anisotropy: [0.3, 0.7]}
milky_liquid:  # juice-like turbid drinks
  kind: dielectric
  ior: [1.34, 1.36]
  medium: {albedo: {min: [0.8, 0.5, 0.1], max: [0.99, 0.85, 0.4]}, density: [400, 1500], anisotropy: [0.0, 0.4]}
frosted_plastic:  # translucent polypropylene: a rough interface over a light, forward-scattering body
  kind: dielectric
  ior: 1.49
  roughness: [0.15, 0.4]
  medium: {albedo: {min: [0.9, 0.9, 0.9], max: [0.99, 0.99, 0.99]}, density: [60, 250], anisotropy: [0.5, 0.8]}
# Roughness that varies over the surface (RoughnessMap): brushing, scratches, smudges
brushed_steel:
  kind: conductor
  color: {min: [0.6, 0.6, 0.6], max: [0.8, 0.8, 0.8]}
  roughness: [0.03, 0.08]
  roughness_map: {kinds: [brushed], high: [0.2, 0.35], scale: [4, 8]}
scratched_metal:
  kind: conductor
  color: {choices: [[0.91, 0.92, 0.92], [0.95, 0.64, 0.54], [0.7, 0.7, 0.7]]}
  roughness: [0.01, 0.05]
  roughness_map: {kinds: [scratched, smudged], high: [0.25, 0.5], scale: [2, 5]}
smudged_glass:  # fingerprints and grease on clear glass
  kind: dielectric
  ior: [1.45, 1.55]
  roughness_map: {kinds: [smudged], high: [0.05, 0.15], scale: [2, 5]}
# Relief (BumpMap, a normal map: shading only, the labels keep the true geometry)
ripple_glass:  # patterned glass of shower screens and doors
  kind: dielectric
  ior: [1.5, 1.53]
  bump_map: {kinds: [ripple], strength: [0.5, 1.0], scale: [6, 14]}
hammered_metal:
  kind: conductor
  color: {choices: [[0.91, 0.92, 0.92], [0.95, 0.64, 0.54], [1.0, 0.78, 0.34]]}
  roughness: [0.02, 0.1]
  bump_map: {kinds: [hammered], strength: [0.5, 1.0], scale: [3, 8]}
# --- Everyday things (scenes.samplers.everyday): printed graphics (Pillow's font; colours: ink, paper), food, plants --
black_plastic:
  kind: plastic
  color: {min: [0.015, 0.015, 0.015], max: [0.04, 0.04, 0.04]}
  roughness: [0.2, 0.45]
book_cover:
  kind: plastic  # laminated board
  texture: {kinds: [cover], resolution: 1024, colors: [{choices: [[0.01, 0.01, 0.012], [0.02, 0.03, 0.08], [0.08, 0.01, 0.01]]}, {choices: [[0.8, 0.75, 0.62], [0.55, 0.65, 0.75], [0.5, 0.6, 0.45], [0.7, 0.7, 0.7], [0.75, 0.55, 0.15], [0.85, 0.85, 0.82], [0.7, 0.4, 0.3]]}]}
  roughness: [0.25, 0.5]
book_pages:
  kind: diffuse
  texture: {kinds: [noise], scale: [48, 96], resolution: 512, colors: [{min: [0.6, 0.57, 0.48], max: [0.7, 0.66, 0.56]}, {min: [0.78, 0.75, 0.65], max: [0.86, 0.83, 0.74]}]}
carton:
  kind: diffuse
  texture: {kinds: [carton], resolution: 1024, colors: [{choices: [[0.01, 0.01, 0.01], [0.02, 0.04, 0.12], [0.1, 0.02, 0.01]]}, {choices: [[0.85, 0.85, 0.82], [0.8, 0.72, 0.55], [0.45, 0.3, 0.17], [0.7, 0.8, 0.85], [0.9, 0.8, 0.45]]}]}
terracotta:
  kind: diffuse
  texture: {kinds: [noise], scale: [24, 64], resolution: 512, colors: [{min: [0.25, 0.08, 0.03], max: [0.35, 0.12, 0.05]}, {min: [0.45, 0.17, 0.08], max: [0.55, 0.24, 0.12]}]}
towel:
  kind: diffuse
  texture: {kinds: [fabric], scale: [40, 64], resolution: 1024, colors: [{choices: [[0.5, 0.5, 0.48], [0.35, 0.3, 0.25], [0.3, 0.38, 0.45], [0.35, 0.42, 0.33], [0.55, 0.5, 0.4]]}, {choices: [[0.85, 0.85, 0.83], [0.7, 0.62, 0.52], [0.6, 0.7, 0.8], [0.62, 0.7, 0.58], [0.85, 0.8, 0.7]]}]}
apple:
  kind: plastic  # a waxy skin
  texture: {kinds: [noise], scale: [6, 12], colors: [{choices: [[0.25, 0.015, 0.01], [0.18, 0.3, 0.02]]}, {choices: [[0.55, 0.05, 0.03], [0.45, 0.55, 0.08], [0.7, 0.45, 0.05]]}]}
  roughness: [0.25, 0.4]
orange:
  kind: plastic
  color: {min: [0.7, 0.2, 0.01], max: [0.85, 0.3, 0.02]}
  roughness: [0.3, 0.45]
  bump_map: {kinds: [orange_peel], strength: [1.0, 2.0], scale: [24, 40]}
lemon:
  kind: plastic
  color: {min: [0.7, 0.55, 0.02], max: [0.85, 0.7, 0.06]}
  roughness: [0.3, 0.45]
  bump_map: {kinds: [orange_peel], strength: [0.8, 1.6], scale: [24, 40]}
banana:
  kind: diffuse
  texture: {kinds: [noise], scale: [8, 16], colors: [{min: [0.35, 0.25, 0.03], max: [0.45, 0.32, 0.05]}, {min: [0.75, 0.6, 0.05], max: [0.85, 0.7, 0.1]}]}
stem:
  kind: diffuse
  color: {min: [0.08, 0.05, 0.02], max: [0.15, 0.1, 0.04]}
soil:
  kind: diffuse
  texture: {kinds: [noise], scale: [32, 64], resolution: 512, colors: [{min: [0.01, 0.008, 0.005], max: [0.03, 0.02, 0.012]}, {min: [0.06, 0.04, 0.025], max: [0.1, 0.07, 0.04]}]}
leaf:
  kind: plastic
  texture: {kinds: [noise], scale: [8, 16], colors: [{min: [0.01, 0.05, 0.01], max: [0.03, 0.1, 0.02]}, {min: [0.05, 0.18, 0.03], max: [0.12, 0.3, 0.06]}]}
  roughness: [0.3, 0.5]
