# @package _global_
# `+affordance=hanging`: train / evaluate only this affordance (omit for every affordance of the dataset)
affordance: hanging
