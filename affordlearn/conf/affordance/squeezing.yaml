# @package _global_
# `+affordance=squeezing`: train / evaluate only this affordance (omit for every affordance of the dataset)
affordance: squeezing
