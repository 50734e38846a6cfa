"""Physics simulation of plans in MuJoCo: the scene and robot as a model, servos, measures."""
