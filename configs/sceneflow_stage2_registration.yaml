# Paper stage 2: only the registration net (predictions end at the registered mono depth).
# clearstereo train --config configs/sceneflow_stage2_registration.yaml --init runs/stage1/checkpoints/model_0100000.pth ...
model: {mono_encoder: vitl}
stage: registration
augment: {crop: [320, 736], min_scale: -0.2, max_scale: 0.4, saturation: [0.0, 1.4]}
batch_size: 4
train_iters: 22
valid_iters: 32
steps: 50000
lr: 0.0005
amp: bf16
num_workers: 8
checkpoint_every: 5000
val_every: 5000
