# Aimed against uniform generation (issue: a data engine that aims), at CPU scale: about 100 minutes on a 2-core CPU (102 min measured, 25 Dec 2026)
# by the glass CPU study's parts (pre-training 11 min; a run's 90 room renders ~4 min and 300 steps ~11 min; the
# aimed runs' 48 probe pairs ~2 min); --shard I/N splits it over machines.
#   clearstereo study configs/study_aimed_cpu.yaml --out out/study_aimed   (Motorcycle: pip install 'clearstereo[real]')
# The glass CPU study's opaque pre-training; from it, for the same seeds, two adaptive arms of 3 rounds x 30 new room
# pairs x 100 steps, beside the opaque rooms (1/4): `uniform` renders each round with the room preset's own weights;
# `aimed` first evaluates its checkpoint on 16 probe pairs rendered for the purpose and moves the family and
# material weights towards what it gets wrong (study.engine: the generator's weights times the error, a floor of
# 0.2 spread over the levels). Both arms: 170 distinct pairs, 300 steps, the same scene seeds each round. Held out
# as in the glass CPU study, and the real Motorcycle pair.
seeds: [0, 1, 2]
train:
  model: {mono_encoder: null, hidden_dims: [32, 32, 32], n_gru_layers: 2}
  augment: {min_scale: 0.0, max_scale: 0.0, stretch_prob: 0.0, eraser_prob: 0.0, asymmetric_prob: 0.0, yjitter: false}
  lr: 0.0004
  num_workers: 0
  threads: 2
  image_every: 1000
  checkpoint_every: 50
budget: {steps: 300, crop: [64, 112], batch_size: 4, train_iters: 6, valid_iters: 12}
data:
  opaque:  # the glass CPU study's 80 opaque rooms (the same config: the same rooms)
    render:
      preset: room
      num_scenes: 80
      seed: 100
      spp: 8
      scene:
        width: 128
        height: 72
        objects:
          glass_count: [0, 0]
          glass_door_prob: 0.0
          families: {mug: 1.0, kitchenware: 0.5, cutlery: 0.8, tableware: 0.8, book: 0.6, carton: 0.6, can: 0.5, fruit: 1.0, plant: 0.3, towel: 0.4}
        materials:
          clutter: {matte_textured: 1.0, glossy_plastic: 1.0, cardboard: 1.0, fabric: 0.5, ceramic: 1.0, brushed_metal: 0.5}
        room:
          glazed_prob: 0.0
  heldout_cycles: {render: {preset: room, num_scenes: 16, seed: 900, backend: blender, spp: 8, scene: {width: 128, height: 72}}}
  kitchen: {world: kitchen, render: {preset: blend, num_scenes: 8, seed: 901, spp: 8, scene: {width: 128, height: 72}}}
  motorcycle: {real: motorcycle}  # Middlebury 2014 Motorcycle (scikit-image's, 741x500): what the fine-tuning costs on a real opaque pair
arms:
  - {name: opaque_pretrain, data: [clearstereo=opaque], seeds: [0], steps: 400}
  - name: uniform
    init: "arm:opaque_pretrain"
    data: ["clearstereo=opaque:0.25"]
    set: [lr=0.0002]
    adaptive: &rounds
      rule: uniform
      rounds: 3
      pairs: 30
      steps: 100
      weight: 0.75
      render: {preset: room, seed: 300, spp: 8, scene: {width: 128, height: 72}}
  - name: aimed
    init: "arm:opaque_pretrain"
    data: ["clearstereo=opaque:0.25"]
    set: [lr=0.0002]
    adaptive: {<<: *rounds, rule: proportional, probe: 16}
control: uniform
evaluate: [clearstereo=heldout_cycles, clearstereo=kitchen, middlebury=motorcycle]
