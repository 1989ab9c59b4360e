# @package _global_
# `+affordance=pouring`: train / evaluate only this affordance (omit for every affordance of the dataset)
affordance: pouring
