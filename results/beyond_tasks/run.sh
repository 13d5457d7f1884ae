#!/bin/sh
# The measurements of results/beyond_tasks/README.md (run from the repository's root, the venv
# active; OUT: where the rows go, default results/beyond_tasks). Settings decided before
# measuring:
# - the 200 situations of each task sampled from seed 0 (`--situations 200 --seed 0`);
# - the protocol's two training demos per task (`train`, recorded by the scripted expert, seed 0);
# - the shared plan rules (the default) for every method;
# - every learner under both orientation rules, paced-slerp (the default) and learned: the
#   learned rule applies to any method's positions, so every method is offered it;
# - the expert re-planned in each situation as the ceiling (`--method expert`);
# - flower_past_obstacle also with the obstacle's frame removed from the demos (the paper's two
#   frames, `experiments.drop_frames`), fwmg only, in `two_frames/`.
# The runs go in order of importance (the rows first); a rerun resumes, so the script
# can be stopped and started again.
set -e
export MUJOCO_GL=egl
OUT=${OUT:-results/beyond_tasks}
RUN="--situations 200 --seed 0 --jobs 2 --no-progress --out $OUT"
T=flower_past_obstacle
fwmg evaluate --task $T --method expert,fwmg,fwmg-direct,tpgmm,tpgmm-augmented,dmp $RUN
fwmg evaluate --task $T --method fwmg --orientation learned $RUN
[ -f $OUT/demos_two_frames/$T/train/index.json ] ||
  python -m experiments.drop_frames $OUT/demos/$T/train $OUT/demos_two_frames/$T/train --keep 3
fwmg evaluate --task $T --method fwmg --demos $OUT/demos_two_frames \
  --situations 200 --seed 0 --jobs 2 --no-progress --out $OUT/two_frames
T=cup_pour
fwmg evaluate --task $T --method expert,fwmg $RUN
fwmg evaluate --task $T --method fwmg --orientation learned $RUN
fwmg evaluate --task $T --method fwmg-direct,tpgmm-augmented $RUN
fwmg evaluate --task $T --method tpgmm,dmp $RUN
for T in cup_pour flower_past_obstacle; do
  fwmg evaluate --task $T --method fwmg-direct,tpgmm,tpgmm-augmented,dmp --orientation learned $RUN
done
