"""clearstereo: transparent and specular stereo datasets with exact ground truth, and the fused monocular-prior
stereo model to fine-tune and evaluate on them.

Subpackages, in the direction data flows: `scenes` (scene description, seeded samplers) -> `materials` (specs,
Booster classes, textures) -> `groundtruth` (exact labels from geometry) and `render` (image backends, camera)
-> `dataset` (the pipeline that writes samples: config, shards, manifest, workers, check, preview, stats) ->
files on disk -> `training` (readers, loss, trainer, evaluation) <-> `model` (networks, checkpoints); `study`
drives them all. The modules at this level are shared by all of them: `schema` (typed config files),
`fileio` (PFM/EXR/PNG/JSON, atomic writes), `sample_format` (the files of one sample), `seeds` (named random
streams), `gltf` (the glTF/GLB reader), `colour`, `figures`, `errors`, and `cli` (the dispatcher).
"""

from importlib import metadata as _metadata

try:
    __version__ = _metadata.version("clearstereo")
except _metadata.PackageNotFoundError:  # a source tree that was not installed
    __version__ = "0+unknown"
