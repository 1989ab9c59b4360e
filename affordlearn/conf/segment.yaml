# affordlearn segment: table plane and object segmentation of the latest ingest artifact.
defaults:
  - base
  - segment: default
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none
