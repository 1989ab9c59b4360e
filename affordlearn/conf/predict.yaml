# affordlearn predict: extract new captures with the trained codebooks, scaler and L, then kNN votes.
defaults:
  - base
  - ingest: default      # the same ingest options as extract: ingest=umd, ingest.index_file=..., patterns
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

model: null              # train artifact: its key or folder (null = latest complete train artifact)
segment:                 # the new captures' rig, over the model's segment config (null: the model's; keys as in
  depth_min_m: null      # conf/segment/default.yaml, which documents them): working depth range, projector
  depth_max_m: null      # baseline, colour-depth registration. Intrinsics and depth scale: ingest.intrinsics
  shadow_baseline_m: null
  registration_px: null
threshold: 0.5           # an affordance is predicted when its mean kNN vote share reaches this
lmca_score: vote         # vote: each split's k-NN vote share (the paper's classifier); soft: every training capture
                         # votes with exp(-d^2) in the split's learnt space, the classes' weights averaged over their
                         # sizes, as transfer's lmca_score=soft: a continuous score to rank captures by
align: none              # moments: before any model sees them, each column of the new captures' features is moved to
                         # the training captures' mean and SD (label-free, as transfer's align; needs >= 2 captures)
