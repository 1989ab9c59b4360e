# @package _global_
# `+affordance=loop_grasping`: train / evaluate only this affordance (omit for every affordance of the dataset)
affordance: loop_grasping
