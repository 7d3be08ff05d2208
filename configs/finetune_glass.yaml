# End-to-end fine-tune from the released checkpoint on SceneFlow plus generated glass/mirror data.
# clearstereo train --config configs/finetune_glass.yaml --init MGStereo.pth \
#   --data sceneflow=/data/SceneFlow:1.0 clearstereo=/data/glass:0.5 --val clearstereo=/data/glass_val --out runs/ft
model: {mono_encoder: vitl}
stage: end-to-end
augment: {crop: [320, 736], min_scale: -0.2, max_scale: 0.4, saturation: [0.0, 1.4]}
batch_size: 2            # per GPU
train_iters: 22
valid_iters: 32
steps: 10000
lr: 0.0001
amp: bf16
num_workers: 8
checkpoint_every: 1000
val_every: 1000
val_samples: 50
