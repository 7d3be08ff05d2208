# The paper-scale study: does generated glass help the fused model where the paper's TranScene did?
# (The paper's supplementary: fine-tuned with TranScene, Booster Trans EPE 7.93 -> 5.67, bad-2 59.8 -> 46.8.)
# From the official checkpoint, SceneFlow alone (the control) against SceneFlow plus 4000 generated room pairs,
# the same steps, crop, batch and iterations, three seeds each; evaluated on Booster (quarter resolution; All,
# Trans, NonTrans, class 0-3) and Middlebury. Paths are relative to this file's folder: edit them to your copies.
#
#   # one machine: renders the 4000 pairs, trains 6 runs, evaluates, reports (resumable: rerun after a kill);
#   # --allow-unequal: the treatment adds 4000 distinct pairs to the control's by design (the paper's question)
#   clearstereo study configs/study_booster.yaml --out /scratch/study_booster --allow-unequal
#   # a SLURM array of 6: every task renders 1/6 of the pairs (as render --shard does), waits for the rest, then
#   # trains and evaluates every 6th run; the task that finishes last writes study.md
#   sbatch --array=0-5 --gres=gpu:1 --wrap "clearstereo study configs/study_booster.yaml --out /scratch/study_booster --allow-unequal"
#
# Cost, from the benches (bench/render_bench.py, bench/train_bench.py): 960x540 room pairs at the preset's 16 spp,
# denoised, render at 58 pairs/hour on a 2-core CPU, so the 4000 pairs are ~69 such CPU-hours (GPU rendering,
# --variant cuda_ad_rgb, is not measured yet). A 320x736 training step of the ViT-L model takes 63-67 s on that
# CPU; GPU step times are not measured yet either, so the training's GPU hours are the first number a GPU run of
# this file gives (train.jsonl records step_time for every step).
seeds: [0, 1, 2]
train: finetune_glass.yaml  # ViT-L, end to end, bf16, the official augmentation
budget: {steps: 10000, crop: [320, 736], batch_size: 2, train_iters: 22, valid_iters: 32}
data:
  sceneflow: {path: ../data/SceneFlow}
  booster: {path: ../data/Booster/train/balanced}
  middlebury: {path: ../data/MiddEval3/trainingH}
  generated:
    render: {preset: room, num_scenes: 4000, seed: 2025, scene: {width: 960, height: 540}}
arms:
  - {name: sceneflow, init: ../checkpoints/MGStereo.pth, data: [sceneflow=sceneflow]}
  - {name: sceneflow_generated, init: ../checkpoints/MGStereo.pth, data: ["sceneflow=sceneflow:1.0", "clearstereo=generated:0.5"]}
control: sceneflow
evaluate: [booster=booster, middlebury=middlebury]
metrics: [epe, bad2, rmse]
workers: 2
