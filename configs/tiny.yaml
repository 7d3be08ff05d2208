# A small fused model that trains on the CPU in a minute or two (40 steps): used by the tests and the README.
model:
  mono_encoder: vits       # DepthAnything V2 small (random weights unless --mono-weights is given)
  hidden_dims: [64, 64, 64]
stage: end-to-end
augment:
  crop: [32, 64]
  min_scale: 0.0
  max_scale: 0.0
  stretch_prob: 0.0
  eraser_prob: 0.0
  asymmetric_prob: 0.0
  yjitter: false
batch_size: 2
train_iters: 3
valid_iters: 4
steps: 40
lr: 0.001
num_workers: 0
threads: 2
checkpoint_every: 20
val_every: 20
val_samples: 2
image_every: 20
