# Paper stage 1 on SceneFlow: ME + ILF without global fusion (DepthAnything V2-L frozen).
# clearstereo train --config configs/sceneflow_stage1_ilf.yaml --mono-weights depth_anything_v2_vitl.pth \
#   --data sceneflow=/data/SceneFlow --out runs/stage1     (batch 32 in total: e.g. torchrun --nproc_per_node 8)
model: {mono_encoder: vitl}
stage: ilf
augment: {crop: [320, 736], min_scale: -0.2, max_scale: 0.4, saturation: [0.0, 1.4]}
batch_size: 4            # per GPU
train_iters: 22
valid_iters: 32
steps: 100000
lr: 0.0002
amp: bf16
num_workers: 8
checkpoint_every: 5000
val_every: 5000
