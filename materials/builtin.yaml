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
wood_floor:
  kind: plastic  # varnished
  texture: {kinds: [wood], scale: [4, 8], colors: [{min: [0.05, 0.025, 0.01], max: [0.15, 0.08, 0.04]}, {min: [0.3, 0.16, 0.07], max: [0.6, 0.4, 0.2]}]}
  roughness: [0.15, 0.4]
wood:
  kind: diffuse
  texture: {kinds: [wood], scale: [2, 5], colors: [{min: [0.04, 0.02, 0.01], max: [0.2, 0.1, 0.05]}, {min: [0.35, 0.2, 0.08], max: [0.7, 0.5, 0.3]}]}
marble:
  kind: plastic
  texture: {kinds: [marble], scale: [1, 3], colors: [{min: [0.05, 0.05, 0.05], max: [0.3, 0.3, 0.32]}, {min: [0.6, 0.6, 0.6], max: [0.85, 0.85, 0.82]}]}
  roughness: [0.02, 0.2]
stone:
  kind: diffuse
  texture: {kinds: [marble, noise], scale: [2, 6], colors: [{min: [0.08, 0.08, 0.07], max: [0.2, 0.18, 0.16]}, {min: [0.3, 0.28, 0.25], max: [0.55, 0.5, 0.45]}]}
tiles:
  kind: plastic  # glazed
  texture: {kinds: [tiles], scale: [4, 10], colors: [{min: [0.05, 0.05, 0.05], max: [0.25, 0.25, 0.25]}, random]}
  roughness: [0.05, 0.25]
brick:
  kind: diffuse
  texture: {kinds: [brick], scale: [4, 8], colors: [{min: [0.25, 0.24, 0.22], max: [0.45, 0.43, 0.4]}, {min: [0.3, 0.08, 0.04], max: [0.55, 0.2, 0.1]}]}
plaster:
  kind: diffuse
  texture: {kinds: [plaster], scale: [2, 6], colors: [{min: [0.25, 0.25, 0.23], max: [0.5, 0.48, 0.45]}, {min: [0.55, 0.53, 0.5], max: [0.85, 0.83, 0.8]}]}
painted:
  kind: plastic
  texture: {kinds: [plaster], scale: [2, 4], colors: [random, random]}
  roughness: [0.3, 0.6]
  bump_map: {kinds: [orange_peel], strength: [0.2, 0.5], scale: [2, 4]}
fabric:
  kind: diffuse
  texture: {kinds: [fabric], scale: [6, 14], colors: [random, random]}
cardboard:
  kind: diffuse
  texture: {kinds: [paper], scale: [2, 4], colors: [{min: [0.02, 0.02, 0.02], max: [0.1, 0.08, 0.06]}, {min: [0.4, 0.28, 0.15], max: [0.7, 0.6, 0.45]}]}
label:
  kind: diffuse
  texture: {kinds: [paper], scale: [3, 6], colors: [{min: [0.01, 0.01, 0.01], max: [0.3, 0.1, 0.1]}, {min: [0.7, 0.7, 0.65], max: [0.95, 0.95, 0.9]}]}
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
window_glass:
  kind: dielectric
  ior: 1.52
# Liquids (inside containers: their glass-side surface takes the glass's IOR as its outside, see scenes.vessels)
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
