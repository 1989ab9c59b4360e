# affordlearn predict: extract new captures with the trained codebooks and material model, then score them with
# one method of evaluation/methods.py, fitted on the train artifact's 25 splits.
defaults:
  - base
  - ingest: default      # the same ingest options as extract: ingest=umd, ingest.index_file=..., patterns
  - evaluate: default    # the baselines' settings (knn, svm, cnn_svm: fitted by evaluate with these)
  - lmca_shared: default
  - _self_
  - experiment: null   # experiment=<name>: a variant measured and worth a try (conf/experiment/)
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

model: null              # train artifact: its key or folder (null: the one trained on synthetic captures)
method: lmca_shared      # lmca, knn, svm, cnn_svm or lmca_shared: the best on doa-rgbd's objects held out one at a
                         # time (docs/EXPERIMENTS.md); an affordance is predicted when its score reaches the
                         # method's threshold
ingest:
  require_labels: false  # predict reads unlabelled captures (a labels.csv there is not used)
segment:                 # the new captures' rig, over the model's segment config (null: the model's value; the keys
                         # as conf/segment/default.yaml documents them). Intrinsics and depth scale: ingest.intrinsics
  depth_min_m: null      # readings nearer are missing
  depth_max_m: null      # readings beyond it are missing
  shadow_baseline_m: null  # the depth camera's projector-camera baseline (m): missing runs it explains are shadow
  registration_px: null  # how far colour and depth may be misregistered (px; 0: registered, as cornell-rgbd)
