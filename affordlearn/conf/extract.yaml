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

# Sharding (see affordlearn/stages/extract.py): shards=N runs every unfinished shard, then merges;
# shard=i shards=N runs shard i alone (a sweep: -m shard='range(N)' shards=N hydra/launcher=slurm).
shards: 1                    # N > 1: run every unfinished shard of N, then merge them
shard: null                  # i: run shard i of `shards` alone (one sweep job); null: all of them
