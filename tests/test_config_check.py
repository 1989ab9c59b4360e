"""Config checked before work, and bad states: one line on stderr, no traceback, exit status 2.

Every case runs the real command line in this process (``affordlearn.cli.main``): the stage's
preflight, Hydra, the config check and the stage itself.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "stages"))
import _evaluation_fakes as fakes  # noqa: E402

from affordlearn import artifacts  # noqa: E402
from affordlearn.cli import main  # noqa: E402
from affordlearn.config_check import ConfigError, check_config, check_lmca  # noqa: E402


def run_cli(capsys, *args) -> tuple[int, str]:
    """Exit status and stderr of ``affordlearn <args>`` run in this process."""
    capsys.readouterr()
    try:
        code = main(list(args))
    except SystemExit as stop:
        code = stop.code if isinstance(stop.code, int) else 1
    return code, capsys.readouterr().err


def assert_one_line(code: int, err: str, *expected: str) -> None:
    """Exit status 2 and exactly one ``affordlearn <stage>: error: ...`` line (logs and bars aside)."""
    errors = [line for line in err.splitlines() if line.startswith("affordlearn ")]
    assert code == 2, err
    assert "Traceback" not in err and "Exception" not in err, err
    assert len(errors) == 1 and ": error: " in errors[0], err
    for text in expected:
        assert text in errors[0], (text, errors[0])


BAD_VALUES = [
    ("n_jobs=abc", ("n_jobs=abc: must be an integer >= 1 or -1",)),
    ("n_jobs=0", ("n_jobs=0: must be an integer >= 1 or -1",)),
    ("lmca.n_components=0", ("lmca.n_components=0: must be an int in the range [1, inf)",)),
    ("lmca.cs=[-1]", ("lmca.cs=[-1]: must be a non-empty list of finite numbers >= 0",)),
    ("lmca.lams=[]", ("lmca.lams=[]: must be a non-empty list",)),
    ("lmca.tol=-1", ("lmca.tol=-1: must be a float in the range [0.0, inf)",)),
    ("split.train_fraction=1.5", ("split.train_fraction=1.5: must be a number in the open interval (0, 1)",)),
    ("split.n_splits=0", ("split.n_splits=0: must be an integer >= 1",)),
    ("split.cv_folds=1", ("split.cv_folds=1: must be an integer >= 2",)),
    ("on_error=stop", ("on_error=stop: must be one of skip, fail",)),
    ("seed=-3", ("seed=-3: must be an integer >= 0",)),
    ("split.n_split=3", ("Could not override 'split.n_split'", "not in struct",)),   # a typo in a key
    # the same typo added with Hydra's own hint, `+` or `++`: refused, not trained with the defaults
    ("+split.grup_by=object", ("split.grup_by: no such setting (the keys of split: cv_folds, group_by, n_splits, "
                               "train_fraction)",)),
    ("++split.grup_by=object", ("split.grup_by: no such setting",)),
    ("+sed=3", ("sed: no such setting (the top-level keys: force, inputs, lmca,",)),
    ("split=defualt", ("Could not find 'split/defualt'", "available options in 'split': default",)),
    ("seed=[1", ("override 'seed=[1'",)),
]


@pytest.mark.parametrize("override, expected", BAD_VALUES, ids=[case[0] for case in BAD_VALUES])
def test_bad_train_config_is_one_line_exit_2_before_any_work(capsys, tmp_path, override, expected):
    code, err = run_cli(capsys, "train", f"outputs_root={tmp_path}", override)
    assert_one_line(code, err, "affordlearn train: error:", *expected)
    assert not (tmp_path / "train").exists()  # nothing started


@pytest.mark.parametrize("override, expected", [
    ("lmca_shared.shift_layouts=0", "lmca_shared.shift_layouts=0: must be an integer >= 1"),
    ("lmca_shared.shift_layouts=many", "lmca_shared.shift_layouts=many: must be an integer >= 1"),
    ("lmca_shared.shift_folds=1", "lmca_shared.shift_folds=1: must be an integer >= 2"),
    ("lmca_shared.max_shift_auc=0.3", "lmca_shared.max_shift_auc=0.3: must be a number in the closed interval [0.5, 1]"),
    ("methods=[lmca,lda]", "methods=[lmca,lda]: must be a list of method ids (lmca, knn, svm, cnn_svm, lmca_shared)"),
])
def test_bad_domain_shift_setting_is_one_line_before_any_work(capsys, tmp_path, override, expected):
    code, err = run_cli(capsys, "transfer", f"outputs_root={tmp_path}", f"captures={tmp_path}", override)
    assert_one_line(code, err, "affordlearn transfer: error:", expected)
    assert not (tmp_path / "transfer").exists()


def test_a_typo_gets_no_hint_to_add_it(capsys, tmp_path):
    code, err = run_cli(capsys, "train", f"outputs_root={tmp_path}", "split.grup_by=object")
    assert_one_line(code, err, "Could not override 'split.grup_by'")
    assert "+split.grup_by" not in err


def test_null_where_the_yaml_says_what_null_does():
    from affordlearn.config_check import preflight

    assert preflight("extract", ["features.fit_sample=null"]) is None  # every capture
    assert preflight("transfer", ["captures=x", "lmca_shared.group_by=null"]) is None  # train's own splits
    assert preflight("transfer", ["captures=x", "lmca_shared.max_shift_auc=0.3"]) == (
        "lmca_shared.max_shift_auc=0.3: must be a number in the closed interval [0.5, 1]")
    assert preflight("extract", ["features.fit_sample=0"]) == (
        "features.fit_sample=0: must be an integer >= 1 or null (every capture)")
    assert preflight("segment", ["segment.voxel_m=null"]) == "segment.voxel_m=null: must be a number (default 0.01)"


def test_a_group_meant_to_be_added_is_no_unknown_key():
    from affordlearn.config_check import preflight

    assert preflight("train", ["+affordance=stirring"]) is None
    assert preflight("train", ["-m", "+affordance=stirring,pouring", "hydra/launcher=joblib"]) is None
    assert preflight("predict", ["captures=x", "ingest=umd"]) is None


@pytest.mark.parametrize("stage, override, expected", [
    ("extract", "segment.mask_source=depth", "segment.mask_source=depth: must be one of auto, plane, dataset"),
    ("extract", "segment.table_surface=flat", "segment.table_surface=flat: must be one of quadratic, plane"),
    ("extract", "ingest.layout=ycb", "ingest.layout=ycb: must be one of folder, bop"),
    ("ingest", "ingest.labels=names", "ingest.labels=names: must be one of file, category, parts"),
    ("predict", "method=lmca_sharde", "method=lmca_sharde: must be one of lmca, knn, svm, cnn_svm, lmca_shared"),
    ("predict", "lmca_shared.cnn_components=-1", "lmca_shared.cnn_components=-1: must be an integer >= 0"),
    ("transfer", "methods=[lmca,knnn]", "methods=[lmca,knnn]: must be a list of method ids (lmca, knn, svm, cnn_svm, lmca_shared)"),
    ("transfer", "lmca_shared.max_shift_auc=0.3", "lmca_shared.max_shift_auc=0.3: must be a number in the closed interval [0.5, 1]"),
])
def test_value_checks_run_before_any_extraction(capsys, tmp_path, tiny_dataset, stage, override, expected):
    code, err = run_cli(capsys, stage, f"outputs_root={tmp_path / 'outputs'}", f"captures={tiny_dataset}", override)
    assert_one_line(code, err, expected)
    assert not (tmp_path / "outputs").exists()  # no ingest, no segment: nothing started


def test_every_job_of_a_sweep_is_checked_before_the_first_runs(capsys, tmp_path):
    code, err = run_cli(capsys, "evaluate", "-m", f"outputs_root={tmp_path}", "evaluate.svm_c=1.0,-1.0")
    assert_one_line(code, err, "evaluate.svm_c=-1.0: must be a number > 0")
    code, err = run_cli(capsys, "evaluate", f"outputs_root={tmp_path}", "evaluate.svm_loss=hinged")
    assert_one_line(code, err, "evaluate.svm_loss=hinged: must be one of squared_hinge, hinge")


def test_every_value_has_the_kind_of_its_default(capsys, tmp_path):
    code, err = run_cli(capsys, "segment", f"outputs_root={tmp_path}", "segment.voxel_m=abc")
    assert_one_line(code, err, "segment.voxel_m=abc: must be a number (default 0.01)")
    code, err = run_cli(capsys, "segment", f"outputs_root={tmp_path}", "segment.plane.iterations=2.5")
    assert_one_line(code, err, "segment.plane.iterations=2.5: must be an integer (default 200)")
    code, err = run_cli(capsys, "ingest", "outputs_root=123")
    assert_one_line(code, err, "outputs_root=123: must be text")


def test_lmca_keys_are_checked_by_the_estimators_constraints():
    check_lmca({"n_components": 3, "n_neighbors": 3, "max_iter": 100, "cv_max_iter": None, "tol": 0.0,
                "cs": [1.0, 10.0], "lams": [0.0, 30.0]})
    with pytest.raises(ConfigError, match=r"^lmca\.n_neighbors=0: must be an int in the range \[1, inf\)$"):
        check_lmca({"n_neighbors": 0})
    with pytest.raises(ConfigError, match=r"^lmca\.max_iter=abc: "):
        check_lmca({"max_iter": "abc"})
    with pytest.raises(ConfigError, match=r"^lmca\.lams=\[1,inf\]: "):
        check_lmca({"lams": [1, float("inf")]})
    check_config({"n_jobs": -1, "split": {"train_fraction": 0.7, "group_by": None}, "method": "lmca_shared"})
    with pytest.raises(ConfigError, match=r"^method=lda: must be one of lmca, knn, svm, cnn_svm, lmca_shared$"):
        check_config({"method": "lda"})


def test_missing_index_file_is_one_line(capsys, tmp_path, tiny_dataset):
    code, err = run_cli(capsys, "ingest", f"captures={tiny_dataset}", f"outputs_root={tmp_path}",
                        "ingest.index_file=listing.csv")
    assert_one_line(code, err, "listing.csv: no such file (ingest.index_file=listing.csv)")


def test_nothing_trainable_then_evaluate_then_reused_skips_under_on_error_fail(capsys, tmp_path):
    fakes.make_features_artifact(tmp_path, with_cnn=False)
    fast = [f"outputs_root={tmp_path}", *fakes.FAST]
    # train with zero trainable affordances: the artifact says why, the exit status is 2
    code, err = run_cli(capsys, "train", *fast, "+affordance=spraying")
    assert_one_line(code, err, "no affordance could be trained", "spraying: not trainable: 2 positives")
    untrained = artifacts.find_latest(tmp_path, "train")
    assert untrained is not None and not list((untrained.path / "models").glob("*.npz"))
    # it is never an input: evaluate refuses it by default and when named, saying why
    for named in ([], [f"inputs.train={untrained.key}"]):
        code, err = run_cli(capsys, "evaluate", f"outputs_root={tmp_path}", "n_jobs=1", *named)
        assert_one_line(code, err, f"train artifact {untrained.key}: no affordance could be trained "
                        "(spraying: not trainable: 2 positives); give another with inputs.train=<key>")
    assert not (tmp_path / "evaluate").exists()
    # on_error=fail is honoured when the complete artifact it would reuse skipped items
    code, err = run_cli(capsys, "train", *fast, "+affordance=spraying", "on_error=fail")
    assert_one_line(code, err, "on_error=fail", "skipped 1 item(s), e.g. spraying: not trainable: 2 positives")
