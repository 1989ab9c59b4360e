# affordlearn extract captures=<folder>: ingest -> segment -> features with one config.
# Each sub-stage hashes only its own section, so `affordlearn features` alone finds this artifact.
defaults:
  - base
  - ingest: default
  - segment: default
  - features: default
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none
