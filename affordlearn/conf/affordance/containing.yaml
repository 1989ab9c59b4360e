# @package _global_
# `+affordance=containing`: train / evaluate only this affordance (omit for every affordance of the dataset)
affordance: containing
