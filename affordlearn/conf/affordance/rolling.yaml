# @package _global_
# `+affordance=rolling`: train / evaluate only this affordance (omit for every affordance of the dataset)
affordance: rolling
