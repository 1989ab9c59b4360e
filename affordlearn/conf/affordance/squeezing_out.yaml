# @package _global_
# `+affordance=squeezing_out`: train / evaluate only this affordance (omit for every affordance of the dataset)
affordance: squeezing_out
