# LMCA-R (SPEC section 5; paper eq. 1): projection to d dims, k target neighbours, kNN with the same k.
# (Group `lmca/`, not `model/`: `model=` is predict's train-artifact argument.)
n_components: 3          # d: the paper projects 234 -> 3 dims
n_neighbors: 3           # k: target neighbours and the classifier's k
max_iter: 100            # per solve; warm starts along the lambda path make later solves short
tol: 1.0e-5
# CV grid (5-fold inside each training split, chosen by F1, warm-started along lambda):
# Standardised inputs at N ~ 190 put the column gradients at the optimum around 10-100: on the
# synthetic dataset CV prefers lambda 30-100, which keeps 45-50% of the columns (paper: 37%).
# Two values of c and four of lambda keep 23 affordances x 25 splits x 5 folds in the time budget.
cs: [1.0, 10.0]                      # c: weight of the impostor (push) term
lams: [3.0, 10.0, 30.0, 100.0]       # lambda: weight of the column group-lasso penalty
