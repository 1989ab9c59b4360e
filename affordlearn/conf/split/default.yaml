# Paper protocol: 25 stratified random 70/30 train/test splits, 5-fold CV inside each training split.
n_splits: 25                 # stratified random train/test splits per affordance
train_fraction: 0.7          # share of the captures in each split's training side
cv_folds: 5                  # CV folds inside each training side (choose c and lambda)
group_by: null           # null: captures are split independently (as the paper did);
                         # object: every view of an object stays on one side (real datasets need it)
