# affordlearn associate: KL divergence between affordances (the paper's Table 2).
defaults:
  - base
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

associate:
  estimator: oas           # shrinkage covariance: oas | ledoit_wolf (25 samples in 234 dims is singular)
  normalise_splits: true   # each split's magnitude vector to sum 1 (compares where the weight goes, not L's scale)
  k_nearest: 3             # neighbours per affordance in Table 2
  divergence: kl           # kl (the paper's, asymmetric) | symmetric_kl (does not reward broad distributions)
  formats: [png, pdf]      # heatmap formats
  dpi: 150                   # heatmap resolution
