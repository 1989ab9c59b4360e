# @package _global_
# `+affordance=pounding`: train / evaluate only this affordance (omit for every affordance of the dataset)
affordance: pounding
