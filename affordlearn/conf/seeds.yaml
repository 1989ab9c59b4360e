# affordlearn seeds: the spread of Table 1's averages over the main run's seed and seeds.extra
# (make paper-tables-seeds runs the extra seeds first, each in <outputs_root>/seeds/<seed>/).
defaults:
  - base
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

seeds:
  extra: [1, 2]            # seeds compared with the main run's `seed` (make paper-tables-seeds SEEDS="1 2")
  real: doa-rgbd           # the labelled real folder (by name) whose transfer table's averages are spread over the seeds
  dpi: 120                   # resolution of the seed-spread figure
