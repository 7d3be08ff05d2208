# Every generator factor measured, one at a time (Infinigen-Stereo's protocol at CPU scale): from the glass CPU
# study's opaque pre-training, each arm fine-tunes as that study's treatment does (1/4 the first 40 opaque rooms,
# 3/4 40 rooms of the room preset) with one factor of the room preset changed, against the preset as it is
# (`default`): the same seeds (200: each arm's rooms are the default's rooms with the one change), pairs (80) and
# steps (300). What each factor buys on class 3 and costs elsewhere, held out on Cycles rooms, the kitchen and
# the real Motorcycle pair. 8 arms x 3 seeds: about 4.5 hours on a 2-core CPU by the glass study's parts (11 min a
# run); split it with --shard I/N (or a SLURM array) over machines or sessions sharing the folder.
#   clearstereo study configs/study_factors_cpu.yaml --out out/study_factors   (Motorcycle: pip install 'clearstereo[real]')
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
  opaque: &opaque  # the glass CPU study's 80 opaque rooms (the same config: the same rooms)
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
  glass_default: &glass {render: {preset: room, num_scenes: 40, seed: 200, spp: 8, scene: {width: 128, height: 72}}}
  glass_no_key:  # no key light (lights.key 0: the lamps, windows and sky alone)
    <<: *glass
    set: [scene.lights.key=0.0]
  glass_no_sensor:  # no camera model (sensor off: the renderer's clean image, tone-mapped)
    <<: *glass
    set: [scene.camera.sensor.enabled=false]
  glass_no_liquids:  # no liquid in any container (objects.filled_prob 0)
    <<: *glass
    set: [scene.objects.filled_prob=0.0]
  glass_half_clutter:  # half the objects (objects.count 6-11 instead of 12-22)
    <<: *glass
    set: ["scene.objects.count=[6,11]"]
  glass_more_glass:  # a larger glass share (objects.glass_count 6-10 instead of 3-6)
    <<: *glass
    set: ["scene.objects.glass_count=[6,10]"]
  glass_two_setups:  # 20 rooms x 2 lighting set-ups (illuminations 2) instead of 40 x 1: the same pairs, half the scenes
    <<: *glass
    set: [num_scenes=20, illuminations=2]
  glass_round_glass:  # round glass only (the shaped, solid and plastic designs' weight given to container and glassware)
    <<: *glass
    set: [scene.objects.families.shaped_glass=0.0, scene.objects.families.solid_glass=0.0, scene.objects.families.clear_plastic=0.0, scene.objects.families.container=1.9, scene.objects.families.glassware=1.1]
  heldout_cycles: {render: {preset: room, num_scenes: 16, seed: 900, backend: blender, spp: 8, scene: {width: 128, height: 72}}}
  kitchen: {world: kitchen, render: {preset: blend, num_scenes: 8, seed: 901, spp: 8, scene: {width: 128, height: 72}}}
  motorcycle: {real: motorcycle}  # Middlebury 2014 Motorcycle (scikit-image's, 741x500): what the fine-tuning costs on a real opaque pair
arms:
  - {name: opaque_pretrain, data: [clearstereo=opaque], seeds: [0], steps: 400}
  - {name: default, init: "arm:opaque_pretrain", data: ["clearstereo=opaque_40:0.25", "clearstereo=glass_default:0.75"], set: [lr=0.0002]}
  - {name: no_key, init: "arm:opaque_pretrain", data: ["clearstereo=opaque_40:0.25", "clearstereo=glass_no_key:0.75"], set: [lr=0.0002]}
  - {name: no_sensor, init: "arm:opaque_pretrain", data: ["clearstereo=opaque_40:0.25", "clearstereo=glass_no_sensor:0.75"], set: [lr=0.0002]}
  - {name: no_liquids, init: "arm:opaque_pretrain", data: ["clearstereo=opaque_40:0.25", "clearstereo=glass_no_liquids:0.75"], set: [lr=0.0002]}
  - {name: half_clutter, init: "arm:opaque_pretrain", data: ["clearstereo=opaque_40:0.25", "clearstereo=glass_half_clutter:0.75"], set: [lr=0.0002]}
  - {name: more_glass, init: "arm:opaque_pretrain", data: ["clearstereo=opaque_40:0.25", "clearstereo=glass_more_glass:0.75"], set: [lr=0.0002]}
  - {name: two_setups, init: "arm:opaque_pretrain", data: ["clearstereo=opaque_40:0.25", "clearstereo=glass_two_setups:0.75"], set: [lr=0.0002]}
  - {name: round_glass, init: "arm:opaque_pretrain", data: ["clearstereo=opaque_40:0.25", "clearstereo=glass_round_glass:0.75"], set: [lr=0.0002]}
control: default
evaluate: [clearstereo=heldout_cycles, clearstereo=kitchen, middlebury=motorcycle]
