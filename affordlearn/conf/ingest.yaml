# affordlearn ingest: index and validate a folder of RGB-D captures.
defaults:
  - base
  - ingest: default
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none
