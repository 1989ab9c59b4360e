# affordlearn select: feature-selection barplots (the paper's Fig. 3-4).
defaults:
  - base
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

select:
  formats: [png, pdf]      # figure formats written per affordance and for the overview
  dpi: 150                 # PNG resolution
