# What does the variety of glass teach? The CPU study's design (configs/study_glass_cpu.yaml) with the glass as
# the factor, on a 2-core CPU in about 80 minutes:
#   clearstereo study configs/study_glass_variety_cpu.yaml --out out/study_variety
# A small RAFT-Stereo (no monocular prior) is trained on opaque rooms; from that one checkpoint, for the same steps,
# seeds and number of distinct pairs (40 opaque + 40 glass rooms each), the control fine-tunes on rooms whose glass
# is today's round glass (container and glassware families, the materials they drew, no marks) and the treatment
# on rooms of the room preset as it is (the shaped, solid and clear-plastic families beside the round ones, their
# materials, fingerprints and dust). Both glass sets are drawn from the same seed: the same rooms, cameras and
# lights where the streams allow, the same share of glass weight (3.0) among the families. Held out, rendered by
# Cycles (training saw Mitsuba only): rooms holding only the new designs, rooms holding only the old, and the
# demo kitchen .blend with the room's mix in it.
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
  round_glass:  # today's glass: round vessels only, today's materials, no marks
    render:
      preset: room
      num_scenes: 40
      seed: 200
      spp: 8
      scene:
        width: 128
        height: 72
        objects:
          families: {container: 2.0, glassware: 1.0, mug: 1.0, kitchenware: 0.5, cutlery: 0.8, tableware: 0.8, book: 0.6, carton: 0.6, can: 0.5, fruit: 1.0, plant: 0.3, towel: 0.4}
        materials:
          marks_prob: 0.0
          vessel: {clear_glass: 3.0, tinted_glass: 1.0, crystal: 0.5, frosted_glass: 0.5, pet_plastic: 0.5, frosted_plastic: 0.3}
  varied_glass: {render: {preset: room, num_scenes: 40, seed: 200, spp: 8, scene: {width: 128, height: 72}}}
  heldout_new:  # only the new designs (their glass weight scaled to 3.0), rendered by Cycles
    render:
      preset: room
      num_scenes: 16
      seed: 900
      backend: blender
      spp: 8
      scene:
        width: 128
        height: 72
        objects:
          families: {shaped_glass: 2.0, solid_glass: 0.36, clear_plastic: 0.64, mug: 1.0, kitchenware: 0.5, cutlery: 0.8, tableware: 0.8, book: 0.6, carton: 0.6, can: 0.5, fruit: 1.0, plant: 0.3, towel: 0.4}
  heldout_old:  # only the round designs of today, rendered by Cycles
    render:
      preset: room
      num_scenes: 16
      seed: 901
      backend: blender
      spp: 8
      scene:
        width: 128
        height: 72
        objects:
          families: {container: 2.0, glassware: 1.0, mug: 1.0, kitchenware: 0.5, cutlery: 0.8, tableware: 0.8, book: 0.6, carton: 0.6, can: 0.5, fruit: 1.0, plant: 0.3, towel: 0.4}
        materials:
          marks_prob: 0.0
          vessel: {clear_glass: 3.0, tinted_glass: 1.0, crystal: 0.5, frosted_glass: 0.5, pet_plastic: 0.5, frosted_plastic: 0.3}
  kitchen: {world: kitchen, render: {preset: blend, num_scenes: 8, seed: 902, spp: 8, scene: {width: 128, height: 72}}}
arms:
  - {name: opaque_pretrain, data: [clearstereo=opaque], seeds: [0], steps: 400}
  - {name: control, init: "arm:opaque_pretrain", data: ["clearstereo=opaque:0.25", "clearstereo=round_glass:0.75"], set: [lr=0.0002]}
  - {name: treatment, init: "arm:opaque_pretrain", data: ["clearstereo=opaque:0.25", "clearstereo=varied_glass:0.75"], set: [lr=0.0002]}
control: control
evaluate: [clearstereo=heldout_new, clearstereo=heldout_old, clearstereo=kitchen]
