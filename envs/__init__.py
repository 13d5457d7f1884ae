"""MuJoCo simulation of the bimanual Panda benchmark: scenes, tasks, control, success checks."""
