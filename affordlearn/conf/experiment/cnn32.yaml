# @package _global_
# affordlearn predict|transfer experiment=cnn32: LMCA-R shared with 32 CNN components instead of 16. On synthetic
# seeds 0, 1, 2 its mean AUC on doa-rgbd was 0.888 / 0.868 / 0.890 against 0.876 / 0.848 / 0.884 (docs/EXPERIMENTS.md),
# but nothing but doa-rgbd's labels says 32: the synthetic CV is flat (0.667 / 0.668 at 16 / 32) and the
# synthetic-vs-real diagnostic tells the first 32 components apart at AUC 0.95. Worth a try on another rig.
lmca_shared:
  cnn_components: 32
