# @package _global_
# `+affordance=stacking`: train / evaluate only this affordance (omit for every affordance of the dataset)
affordance: stacking
