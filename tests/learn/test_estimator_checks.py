"""scikit-learn's common estimator checks on LMCA and LMCAClassifier."""

from sklearn.utils.estimator_checks import parametrize_with_checks

from affordlearn.learn import LMCA, LMCAClassifier


# Some checks use two input columns, hence d = 2, and one fits 10 samples whose
# smallest class has 3 members, hence k = 2 (k = 3 would need 4 per class and
# rightly refuses); a small max_iter keeps them fast: they test conventions.
CHECKED = [
    LMCA(n_components=2, n_neighbors=2, max_iter=30),
    LMCAClassifier(n_components=2, n_neighbors=2, max_iter=30),
]


@parametrize_with_checks(CHECKED)
def test_sklearn_conventions(estimator, check):
    check(estimator)
