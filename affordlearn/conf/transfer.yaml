# affordlearn transfer captures=<labelled folder>: predict's methods on labelled captures, scored against their
# labels: the model trained on the synthetic data (the one train artifact made from synthetic captures, or
# inputs.train=<key>), the baselines evaluate fitted on its splits (their settings: the evaluate group), LMCA-R
# shared (the lmca_shared group) and two label-blind baselines.
defaults:
  - base
  - evaluate: default
  - lmca_shared: default
  - _self_
  - experiment: null   # experiment=<name>: a variant measured and worth a try (conf/experiment/)
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

captures: null           # folder of labelled captures (docs/OWN_DATA.md layout, labels.csv required)
methods: [lmca, knn, svm, cnn_svm, lmca_shared]   # the rows of the table (evaluation/methods.py), in this order
