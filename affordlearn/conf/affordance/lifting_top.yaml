# @package _global_
# `+affordance=lifting_top`: train / evaluate only this affordance (omit for every affordance of the dataset)
affordance: lifting_top
