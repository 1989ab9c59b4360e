# @package _global_
# `+affordance=drinking`: train / evaluate only this affordance (omit for every affordance of the dataset)
affordance: drinking
