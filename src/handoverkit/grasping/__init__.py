"""Grasp planners and the robot-to-human handover orientation methods (`grasping.orientation`).

The modules are not imported here: import the one you use.
"""
