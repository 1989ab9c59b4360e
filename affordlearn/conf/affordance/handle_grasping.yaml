# @package _global_
# `+affordance=handle_grasping`: train / evaluate only this affordance (omit for every affordance of the dataset)
affordance: handle_grasping
