# affordlearn synth: write the default synthetic capture dataset (SPEC section 7).
defaults:
  - base
  - synth: default
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none
