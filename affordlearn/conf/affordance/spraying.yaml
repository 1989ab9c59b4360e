# @package _global_
# `+affordance=spraying`: train / evaluate only this affordance (omit for every affordance of the dataset)
affordance: spraying
