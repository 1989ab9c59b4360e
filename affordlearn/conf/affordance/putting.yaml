# @package _global_
# `+affordance=putting`: train / evaluate only this affordance (omit for every affordance of the dataset)
affordance: putting
