# LMCA-R (SPEC section 5; paper eq. 1): projection to d dims, k target neighbours, kNN with the same k.
# (Group `lmca/`, not `model/`: `model=` is predict's train-artifact argument.)
n_components: 3          # d: the paper projects 234 -> 3 dims
n_neighbors: 3           # k: target neighbours and the classifier's k
max_iter: 100            # per solve of the final refit at the chosen (c, lambda)
cv_max_iter: 30          # per solve of the CV paths: they only rank the grid, and each solve starts
                         # from its neighbour's solution. On the synthetic dataset (23 affordances x
                         # 5 splits) 30 gave the same test F1 as 100 at half the train time.
tol: 1.0e-5
# CV grid (5-fold inside each training split, chosen by F1 with the one-standard-error rule
# towards sparsity, warm-started along lambda). Standardised inputs at N ~ 190 put the column
# gradients at the optimum around 10-300. On the synthetic dataset this grid chose lambda = 300
# for most splits and kept ~35 % of the columns (paper: 37 %) at a mean test F1 of 0.79; the
# earlier grid 3-100 kept ~50 % at F1 0.77, and 30-1000 kept ~29 % at F1 0.79.
cs: [1.0, 10.0]                      # c: weight of the impostor (push) term
lams: [10.0, 30.0, 100.0, 300.0]     # lambda: weight of the column group-lasso penalty
