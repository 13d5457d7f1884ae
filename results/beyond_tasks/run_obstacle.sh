#!/bin/sh
# flower_past_obstacle's measurements (see run.sh for the settings). The demos carry frame 3
# (the obstacle): fwmg's transport segment and TP-GMM's get (source, target, obstacle),
# fwmg-direct every frame; the two-frame method is fwmg on the same demos without frame 3
# (python -m experiments.drop_frames), in its own folder.
set -e
T=flower_past_obstacle
OUT=results/beyond_tasks/$T
D=results/beyond_tasks/demos
[ -f $D/$T/train/index.json ] || fwmg record --task $T --set train --out $D --jobs 1
python -m experiments.drop_frames $D/$T/train results/beyond_tasks/demos_two_frames/$T/train
while [ ! -f envs/situations/${T}_random20.json ]; do sleep 10; done
export MUJOCO_GL=egl
fwmg evaluate --task $T --method fwmg,fwmg-direct,tpgmm,tpgmm-augmented,dmp \
  --situations random20 --demos $D --out $OUT --jobs 1 --no-progress
fwmg evaluate --task $T --method fwmg --situations random20 \
  --demos results/beyond_tasks/demos_two_frames --out $OUT/two_frames --jobs 1 --no-progress
fwmg evaluate --task $T --method fwmg --orientation learned \
  --situations random20 --demos $D --out $OUT --jobs 1 --no-progress
python -m experiments.expert_ceiling --task $T --situations random20 --out $OUT/expert.jsonl
