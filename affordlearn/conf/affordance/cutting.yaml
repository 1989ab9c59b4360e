# @package _global_
# `+affordance=cutting`: train / evaluate only this affordance (omit for every affordance of the dataset)
affordance: cutting
