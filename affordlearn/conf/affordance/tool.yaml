# @package _global_
# `+affordance=tool`: train / evaluate only this affordance (omit for every affordance of the dataset)
affordance: tool
