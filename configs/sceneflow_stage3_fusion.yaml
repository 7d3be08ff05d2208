# Paper stage 3: the whole global fusion, the rest frozen; batch 48 in total. The 50k-step checkpoint is the
# released one.
model: {mono_encoder: vitl}
stage: fusion
augment: {crop: [320, 736], min_scale: -0.2, max_scale: 0.4, saturation: [0.0, 1.4]}
batch_size: 6            # per GPU, 8 GPUs
train_iters: 22
valid_iters: 32
steps: 50000
lr: 0.0005
amp: bf16
num_workers: 8
checkpoint_every: 5000
val_every: 5000
