# Aimed against uniform generation, tiny: the mechanics of adaptive arms in under a minute on a 2-core CPU, not an answer.
#   clearstereo study configs/study_aimed_tiny.yaml --out out/study_aimed_tiny
# A short pre-training on opaque primitives; from it, two adaptive arms of two rounds each, two seeds: `uniform`
# renders each round's pairs with the generator's own weights, `aimed` first evaluates its checkpoint on a probe
# set rendered for the purpose and weights the families and materials by their error there (study.engine);
# `redrawn` draws anew each of the uniform arm's pairs whose bad-2 under its checkpoint is above 60 %, up to twice
# (FoundationStereo's curation). All see the same pairs, steps and scene seeds. Every round's weights, probe errors
# and redraws: study.json, study.md, plots/rounds_*.png.
seeds: [0, 1]
train:
  model: {mono_encoder: null, hidden_dims: [32, 32, 32], n_gru_layers: 2}
  augment: {min_scale: 0.0, max_scale: 0.0, stretch_prob: 0.0, eraser_prob: 0.0, asymmetric_prob: 0.0, yjitter: false}
  lr: 0.0004
  num_workers: 0
  threads: 2
  image_every: 1000
  checkpoint_every: 1000
budget: {steps: 4, crop: [32, 64], batch_size: 2, train_iters: 3, valid_iters: 4}
data:
  opaque: {render: {preset: tiny, num_scenes: 4, seed: 21, spp: 4, scene: {objects: {families: {primitive: 1.0}}}}}
  heldout: {render: {preset: tiny, num_scenes: 3, seed: 23, spp: 4}}
arms:
  - {name: pre, data: [clearstereo=opaque], seeds: [0]}
  - name: uniform
    init: "arm:pre"
    adaptive: &rounds
      rule: uniform
      rounds: 2
      pairs: 3
      steps: 2
      render: {preset: tiny, seed: 22, spp: 4}
  - name: aimed
    init: "arm:pre"
    adaptive: {<<: *rounds, rule: proportional, probe: 3}
  - name: redrawn
    init: "arm:pre"
    adaptive: {<<: *rounds, rule: redraw, threshold: 60, redraws: 2}
control: uniform
evaluate: [clearstereo=heldout]
