# affordlearn transfer captures=<labelled folder>: a model trained on the synthetic data (the latest
# train artifact, or inputs.train=<key>) scored on real captures, with kNN / SVM / CNN-SVM trained
# on the same splits (their settings: the evaluate group) and two label-blind baselines.
defaults:
  - base
  - evaluate: default
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

captures: null           # folder of labelled captures (SPEC section 3 layout, labels.csv required)
segment:                 # the new captures' rig, over the model's segment config (null: the model's; keys as in
  depth_min_m: null      # conf/segment/default.yaml, which documents them): working depth range, projector
  depth_max_m: null      # baseline, colour-depth registration. Intrinsics and depth scale: ingest.intrinsics
  shadow_baseline_m: null
  registration_px: null
threshold: 0.5           # LMCA-R and kNN call a capture positive when the mean vote share reaches this
domain_shift_folds: 5    # object-grouped folds of the synthetic-vs-real diagnostic per feature group
domain_shift_layouts: 8  # fold layouts it is measured on (the first deterministic, the rest seeded): domain_shift.csv
                         # has their mean AUC (auc) and highest (auc_max); a group is shared when auc_max is in bound
vote: balanced           # balanced: each k-NN vote (LMCA-R and kNN) weighs 1 / its class's training size, since the
                         # real captures' share of positives is unknown; plain: the paper's majority of the k votes
lmca_score: soft         # how every LMCA-R row scores a capture. soft: each synthetic training capture votes with
                         # exp(-d^2) in the learnt space (d in units of LMCA-R's margin), the classes' weights
                         # averaged over their sizes: a continuous score, so ROC AUC can rank; vote: the k-NN
                         # vote share as predict gives it (balanced as `vote` says). Positive at `threshold`.
align: none              # moments: before any model sees them, each column of the real captures' features and CNN
                         # embedding is moved to the synthetic captures' mean and SD (label-free adaptation; the
                         # domain-shift diagnostic, which picks the shared groups, still sees them as captured)
baselines: [knn, svm, cnn_svm]   # the baselines scored beside LMCA-R (fitted on each split, CV-chosen PCA)
shared_groups:           # LMCA-R, shared groups (an extra row): the feature groups synthetic and real captures
  max_shift_auc: 0.8     # share, i.e. whose synthetic-vs-real AUC (domain_shift.csv, no labels) is at most this on
                         # every fold layout (auc_max);
                         # LMCA-R cross-validated on them over 25 splits (drawn as group_by says); null: off
  cnn_components: 16     # and the first this many principal components of the CNN embedding (CNN-SVM's input,
                         # axes fitted as cnn_axes says) as further columns; 0: off
  cnn_axes: synthetic    # synthetic: the axes are fitted on each split's synthetic training captures (CNN-SVM's PCA);
                         # pooled: on those and the real captures, each domain centred on its own mean (the real
                         # captures' embeddings enter the axes, never their labels)
  group_by: object       # the row's 25 splits and CV folds keep every view of a synthetic object on one side (train's
                         # plan redrawn as with split.group_by=object, same seeds), so c and lambda are chosen on
                         # objects the folds did not train on, as the real ones are; null: train's own splits
validation:              # LMCA-R, real-validated (an extra row): off when folds = 0
  folds: 0               # k >= 2: real objects dealt into k folds (seeded); each fold is scored by the
                         # choice that did best on the other folds' objects, never on its own
  choose: [groups, c_lam]   # groups: leave out the most domain-shifted feature groups; c_lam: one (c, lambda)
