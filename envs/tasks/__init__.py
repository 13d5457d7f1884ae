"""One module per task; ``envs.registry`` lists them."""
