# @package _global_
# `+affordance=scraping`: train / evaluate only this affordance (omit for every affordance of the dataset)
affordance: scraping
