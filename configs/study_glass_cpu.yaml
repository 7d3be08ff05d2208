# Does generated glass teach? A fine-tuning experiment that runs on a 2-core CPU in about 100 minutes:
#   clearstereo study configs/study_glass_cpu.yaml --out out/study_glass   (Motorcycle: pip install 'clearstereo[real]')
# A small RAFT-Stereo (no monocular prior: DepthAnything's released weights are what make the prior worth having,
# and they are not at hand here) is first trained on opaque rooms only (SceneFlow-like: every transparent family,
# window pane and glass door left out). From that one checkpoint, for the same steps and seeds, the control goes
# on with 80 opaque rooms and the treatment fine-tunes on 1/4 opaque rooms (40 of them) and 3/4 rooms of the room
# preset as it is (40: glassware, bottles, liquids, panes): both arms 80 distinct pairs, so a difference is the
# glass, not the amount of data. Held out: rooms of another seed rendered by the other backend (Cycles), the demo
# kitchen .blend world with our objects in it, and a real opaque pair (Middlebury's Motorcycle, as scikit-image
# ships it) for what the fine-tuning costs on real data.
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
  opaque: &opaque  # 80 rooms: the control sees as many distinct pairs as the treatment (40 opaque + 40 glass)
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
  opaque_40: {<<: *opaque, set: [num_scenes=40]}  # the first 40 of them (same seed, the same rooms): the treatment's share
  glass: {render: {preset: room, num_scenes: 40, seed: 200, spp: 8, scene: {width: 128, height: 72}}}
  heldout_cycles: {render: {preset: room, num_scenes: 16, seed: 900, backend: blender, spp: 8, scene: {width: 128, height: 72}}}
  kitchen: {world: kitchen, render: {preset: blend, num_scenes: 8, seed: 901, spp: 8, scene: {width: 128, height: 72}}}
  motorcycle: {real: motorcycle}  # Middlebury 2014 Motorcycle (scikit-image's, 741x500): what the fine-tuning costs on a real opaque pair
arms:
  - {name: opaque_pretrain, data: [clearstereo=opaque], seeds: [0], steps: 400}
  - {name: control, init: "arm:opaque_pretrain", data: [clearstereo=opaque], set: [lr=0.0002]}
  - {name: treatment, init: "arm:opaque_pretrain", data: ["clearstereo=opaque_40:0.25", "clearstereo=glass:0.75"], set: [lr=0.0002]}
control: control
evaluate: [clearstereo=heldout_cycles, clearstereo=kitchen, middlebury=motorcycle]
