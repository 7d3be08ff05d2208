# Does generated glass teach? A fine-tuning experiment that runs on a 2-core CPU in about 90 minutes:
#   clearstereo study configs/study_glass_cpu.yaml --out out/study_glass
# A small RAFT-Stereo (no monocular prior: DepthAnything's released weights are what make the prior worth having,
# and they are not at hand here) is first trained on opaque rooms only (SceneFlow-like: every transparent family,
# window pane and glass door left out). From that one checkpoint, for the same steps and seeds, the control goes
# on with opaque rooms and the treatment fine-tunes on 1/4 opaque rooms and 3/4 rooms of the room preset as it is
# (glassware, bottles, liquids, panes). (150 steps with half glass moved class-3 EPE the same way but within the
# spread between seeds; README, "Does the data help?") Held out: rooms of another seed rendered by the other backend (Cycles),
# and the demo kitchen .blend world with our objects in it. Point an arm-free `evaluate:` entry at a real opaque
# set (middlebury=/data/MiddEval3/trainingQ, eth3d=/data/ETH3D) to see what the fine-tuning costs there.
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
  opaque:
    render:
      preset: room
      num_scenes: 40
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
  glass: {render: {preset: room, num_scenes: 40, seed: 200, spp: 8, scene: {width: 128, height: 72}}}
  heldout_cycles: {render: {preset: room, num_scenes: 16, seed: 900, backend: blender, spp: 8, scene: {width: 128, height: 72}}}
  kitchen: {world: kitchen, render: {preset: blend, num_scenes: 8, seed: 901, spp: 8, scene: {width: 128, height: 72}}}
arms:
  - {name: opaque_pretrain, data: [clearstereo=opaque], seeds: [0], steps: 400}
  - {name: control, init: "arm:opaque_pretrain", data: [clearstereo=opaque], set: [lr=0.0002]}
  - {name: treatment, init: "arm:opaque_pretrain", data: ["clearstereo=opaque:0.25", "clearstereo=glass:0.75"], set: [lr=0.0002]}
control: control
evaluate: [clearstereo=heldout_cycles, clearstereo=kitchen]
