# @package _global_
# `+affordance=opening`: train / evaluate only this affordance (omit for every affordance of the dataset)
affordance: opening
