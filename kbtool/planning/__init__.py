"""Whole-body planning: the robot model, IK with collision barriers, feasibility, the planner.

Plans from a knowledge base and a robot; planning with vision and scenarios are
jobs in :mod:`kbtool.tasks`.
"""
