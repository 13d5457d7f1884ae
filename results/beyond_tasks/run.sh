#!/bin/sh
# The measurements of results/beyond_tasks/README.md, for one task ($1: cup_pour or
# flower_past_obstacle). Settings decided before measuring: the stored random20 situations,
# seed 0, the two stored training situations' expert demos (fwmg record --set train), every
# method with its defaults and today's plan rules (--reference feasible); fwmg also with
# --orientation learned; the expert's ceiling = one expert run per situation (no retry).
# One worker per task; the two tasks run side by side (two processes in all).
set -e
T=$1
OUT=results/beyond_tasks/$T
D=results/beyond_tasks/demos
[ -f $D/$T/train/index.json ] || fwmg record --task $T --set train --out $D --jobs 1
export MUJOCO_GL=egl
fwmg evaluate --task $T --method fwmg,fwmg-direct,tpgmm,tpgmm-augmented,dmp \
  --situations random20 --demos $D --out $OUT --jobs 1 --no-progress
fwmg evaluate --task $T --method fwmg --orientation learned \
  --situations random20 --demos $D --out $OUT --jobs 1 --no-progress
python -m experiments.expert_ceiling --task $T --situations random20 --out $OUT/expert.jsonl
