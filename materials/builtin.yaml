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
