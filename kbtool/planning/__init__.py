"""Planning: the robot model from its profile and whole-body IK (the planner comes next)."""
