#!/bin/sh
# The measurements of results/beyond_tasks/README.md (run from the repository's root, the venv
# active). Settings decided before measuring:
# - the 200 situations of each task sampled from seed 0 (`--situations 200 --seed 0`);
# - the protocol's two training demos per task (`train`, recorded by the scripted expert, seed 0);
# - the shared plan rules (the default) for every method;
# - every learner under both orientation rules, paced-slerp (the default) and learned: the
#   learned rule applies to any method's positions, so every method is offered it;
# - the expert re-planned in each situation as the ceiling (`--method expert`);
# - flower_past_obstacle also with the obstacle's frame removed from the demos (the paper's two
#   frames, `experiments.drop_frames`), fwmg only, in `two_frames/`.
set -e
export MUJOCO_GL=egl
OUT=results/beyond_tasks
LEARNERS=fwmg,fwmg-direct,tpgmm,tpgmm-augmented,dmp
for T in flower_past_obstacle cup_pour; do
  fwmg evaluate --task $T --method expert,$LEARNERS --situations 200 --seed 0 \
    --jobs 2 --no-progress --out $OUT
  fwmg evaluate --task $T --method $LEARNERS --orientation learned --situations 200 --seed 0 \
    --jobs 2 --no-progress --out $OUT
done
T=flower_past_obstacle
python -m experiments.drop_frames $OUT/demos/$T/train $OUT/demos_two_frames/$T/train --keep 3
fwmg evaluate --task $T --method fwmg --demos $OUT/demos_two_frames --situations 200 --seed 0 \
  --jobs 2 --no-progress --out $OUT/two_frames
