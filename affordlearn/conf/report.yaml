# affordlearn report: one Markdown + one self-contained HTML page with every table and figure.
defaults:
  - base
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

report:
  title: "affordlearn: Invariant Feature Mappings (Hjelm et al. 2019), reproduced"   # the pages' title
