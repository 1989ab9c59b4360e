# LMCA-R (SPEC section 5; paper eq. 1): projection to d dims, k target neighbours, kNN with the same k.
# (Group `lmca/`, not `model/`: `model=` is predict's train-artifact argument.)
n_components: 3          # d: the paper projects 234 -> 3 dims
n_neighbors: 3           # k: target neighbours and the classifier's k
max_iter: 300
tol: 1.0e-5
init: pca
# CV grid (5-fold inside each training split, chosen by F1, warm-started along lambda):
# Standardised inputs at N ~ 190 put the column gradients at the optimum around 10-100, so lambda
# from 1 (keeps most columns) to 30 (keeps ~15-40%) spans the paper's "37% kept". Two values of c
# and four of lambda keep 23 affordances x 25 splits x 5 folds inside the time budget.
cs: [0.1, 1.0]                       # c: weight of the impostor (push) term
lams: [1.0, 3.0, 10.0, 30.0]         # lambda: weight of the column group-lasso penalty
