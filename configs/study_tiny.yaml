# A tiny study that runs in a few minutes on a laptop CPU: the mechanics of `clearstereo study`, not an answer.
#   clearstereo study configs/study_tiny.yaml --out out/study_tiny
# Two arms from random weights (a control on opaque primitives, a treatment with glassware mixed in, as many
# distinct pairs each), two seeds,
# a few steps each, evaluated on a held-out tiny set it renders itself.
seeds: [0, 1]
train:  # every arm's training config (a file name works too: train: tiny.yaml)
  model: {mono_encoder: null, hidden_dims: [32, 32, 32], n_gru_layers: 2}
  augment: {min_scale: 0.0, max_scale: 0.0, stretch_prob: 0.0, eraser_prob: 0.0, asymmetric_prob: 0.0, yjitter: false}
  lr: 0.0004
  num_workers: 0
  threads: 2
  image_every: 1000
  checkpoint_every: 1000
budget: {steps: 6, crop: [32, 64], batch_size: 2, train_iters: 3, valid_iters: 4}
data:  # fair arms: the control's 8 opaque pairs against the treatment's 4 opaque (the first 4 of them) + 4 glass
  opaque: &opaque {render: {preset: tiny, num_scenes: 8, seed: 11, spp: 4, scene: {objects: {families: {primitive: 1.0}}}}}
  opaque_4: {<<: *opaque, set: [num_scenes=4]}
  glass: {render: {preset: tiny, num_scenes: 4, seed: 12, spp: 4, scene: {objects: {families: {glassware: 1.0}}}}}
  heldout: {render: {preset: tiny, num_scenes: 3, seed: 13, spp: 4}}
arms:
  - {name: control, data: [clearstereo=opaque]}
  - {name: treatment, data: ["clearstereo=opaque_4:0.5", "clearstereo=glass:0.5"]}
control: control
evaluate: [clearstereo=heldout]
