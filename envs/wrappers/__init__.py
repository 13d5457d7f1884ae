"""The standard interfaces over a task: Gymnasium and dm_env environments."""
