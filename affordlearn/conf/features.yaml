# affordlearn features: the 234-dim named feature vector of the latest segment artifact.
defaults:
  - base
  - features: default
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none
