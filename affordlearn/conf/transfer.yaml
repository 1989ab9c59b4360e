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
segment:                 # the new captures' rig, over the model's segment config (null: the model's value; the keys
                         # as conf/segment/default.yaml documents them). Intrinsics and depth scale: ingest.intrinsics
  depth_min_m: null      # readings nearer are missing
  depth_max_m: null      # readings beyond it are missing
  shadow_baseline_m: null  # the depth camera's projector-camera baseline (m): missing runs it explains are shadow
  registration_px: null  # how far colour and depth may be misregistered (px; 0: registered, as cornell-rgbd)
