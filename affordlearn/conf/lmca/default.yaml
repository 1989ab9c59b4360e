# LMCA-R (SPEC section 5; paper eq. 1): projection to d dims, k target neighbours, kNN with the same k.
# (Group `lmca/`, not `model/`: `model=` is predict's train-artifact argument.)
n_components: 3          # d: the paper projects 234 -> 3 dims
n_neighbors: 3           # k: target neighbours and the classifier's k
max_iter: 300
tol: 1.0e-5
init: pca
# CV grid (5-fold inside each training split, chosen by F1, warm-started along lambda):
cs: [0.1, 1.0, 10.0]                 # c: weight of the impostor (push) term
lams: [0.01, 0.03, 0.1, 0.3]         # lambda: weight of the column group-lasso penalty
