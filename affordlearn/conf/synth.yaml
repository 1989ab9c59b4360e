# affordlearn synth: write the default synthetic capture dataset (README, "The pipeline").
defaults:
  - base
  - synth: default
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none
