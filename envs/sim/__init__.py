"""The simulation: the scene, the controller, an episode, a trial and its outcome."""
