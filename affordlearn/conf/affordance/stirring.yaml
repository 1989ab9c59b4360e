# @package _global_
# `+affordance=stirring`: train / evaluate only this affordance (omit for every affordance of the dataset)
affordance: stirring
