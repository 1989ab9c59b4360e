# affordlearn evaluate: kNN / SVM / CNN-SVM on the train artifact's splits; Table 1, the comparison
# with the paper's averages and (ablation=true) LMCA-R F1 against the projection dimension d.
defaults:
  - base
  - evaluate: default
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

ablation: false          # true: also refit LMCA-R for every d in evaluate.ablation_dims (make paper-tables)
