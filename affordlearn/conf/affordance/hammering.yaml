# @package _global_
# `+affordance=hammering`: train / evaluate only this affordance (omit for every affordance of the dataset)
affordance: hammering
