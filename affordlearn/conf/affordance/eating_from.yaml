# @package _global_
# `+affordance=eating_from`: train / evaluate only this affordance (omit for every affordance of the dataset)
affordance: eating_from
