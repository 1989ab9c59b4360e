# @package _global_
# `+affordance=shaking`: train / evaluate only this affordance (omit for every affordance of the dataset)
affordance: shaking
