# @package _global_
# `+affordance=playing`: train / evaluate only this affordance (omit for every affordance of the dataset)
affordance: playing
