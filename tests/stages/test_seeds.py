"""`affordlearn seeds` over evaluate artifacts of two seeds (fake Table 1s, real manifests)."""

from __future__ import annotations

import pandas as pd
import pytest

from affordlearn import artifacts
from affordlearn.errors import AffordlearnError
from affordlearn.analysis.seeds import transfer_spread_text
from affordlearn.stages import seeds


def _fake_run(root, seed, lmca, knn, kept):
    cfg = {"outputs_root": str(root)}
    train = artifacts.produce(cfg, "train", config={"seed": seed}, inputs={}, build=lambda out: None)

    def build(out):
        pd.DataFrame([{"affordance": "average", "status": "ok", "knn_f1": knn, "lmca_f1": lmca, "svm_f1": 0.5,
                       "cnn_svm_f1": 0.6, "knn_accuracy": 80, "lmca_accuracy": 85, "svm_accuracy": 70,
                       "cnn_svm_accuracy": 75, "lmca_kept_percent": kept}]).to_csv(out.dir / "table1.csv", index=False)

    return artifacts.produce(cfg, "evaluate", config={"seed": seed}, inputs={"train": train}, build=build)


def _compose(outputs, overrides):
    from hydra import compose, initialize_config_dir

    from affordlearn.stages._common import CONF_DIR

    with initialize_config_dir(CONF_DIR, version_base="1.3"):
        return compose("seeds", overrides=[f"outputs_root={outputs}", *overrides])


def test_spread_over_the_main_run_and_an_extra_seed(tmp_path):
    _fake_run(tmp_path, 0, 0.70, 0.60, 30.0)  # the main run, seed 0
    _fake_run(tmp_path / "seeds" / "1", 1, 0.60, 0.65, 40.0)
    art = seeds.run(_compose(tmp_path, ["seeds.extra=[1]"]))
    per_seed = pd.read_csv(art.file("seeds.csv"))
    assert per_seed["seed"].tolist() == [0, 1] and per_seed["lmca_best"].tolist() == [True, False]
    spread = pd.read_csv(art.file("spread.csv")).set_index("quantity")
    assert spread.loc["lmca_f1", "mean"] == pytest.approx(0.65)
    assert spread.loc["lmca_f1", "std"] == pytest.approx(pd.Series([0.7, 0.6]).std())
    assert spread.loc["lmca_kept_percent", "min"] == 30 and spread.loc["lmca_kept_percent", "max"] == 40
    assert spread.loc["lmca_best_share", "mean"] == 0.5
    assert "| LMCA-R has the best average F1 | 1 of 2 seeds |" in art.file("spread.md").read_text()
    assert art.file("figures/seed_spread.png").stat().st_size > 1000
    with pytest.raises(AffordlearnError, match="no complete evaluate artifact for seed 2"):
        seeds.run(_compose(tmp_path, ["seeds.extra=[1,2]"]))
    with pytest.raises(AffordlearnError, match="seeds.extra"):
        seeds.run(_compose(tmp_path, ["seeds.extra=[0]"]))


def _fake_transfer(root, evaluate, shared_auc, purpose_note=None, real="doa-rgbd"):
    cfg = {"outputs_root": str(root)}
    train = artifacts.upstream(root, evaluate, "train")

    def build(out):
        pd.DataFrame([{"affordance": "hanging", "lmca_f1": 0.1, "lmca_auc": 0.5},
                      {"affordance": "average", "lmca_f1": 0.4, "lmca_auc": 0.8, "cnn_svm_f1": 0.5, "cnn_svm_auc": 0.85,
                       "lmca_shared_f1": 0.6, "lmca_shared_auc": shared_auc}]).to_csv(out.dir / "transfer.csv",
                                                                                           index=False)
        out.note("captures", f"/data/{real}")  # the labelled folder it scored

    return artifacts.produce(cfg, "transfer", config={"shared": shared_auc, "real": real}, inputs={"train": train},
                             build=build)


def test_spread_takes_each_seeds_transfer_table_when_there(tmp_path):
    main = _fake_run(tmp_path, 0, 0.70, 0.60, 30.0)
    extra = _fake_run(tmp_path / "seeds" / "1", 1, 0.60, 0.65, 40.0)
    art = seeds.run(_compose(tmp_path, ["seeds.extra=[1]"]))
    assert "transfer_key" not in pd.read_csv(art.file("seeds.csv")).columns  # no transfer yet: Table 1 only
    assert transfer_spread_text(art) == ""
    _fake_transfer(tmp_path, main, 0.86)
    _fake_transfer(tmp_path / "seeds" / "1", extra, 0.84)
    art = seeds.run(_compose(tmp_path, ["seeds.extra=[1]"]))
    per_seed = pd.read_csv(art.file("seeds.csv"))
    assert per_seed["transfer_lmca_shared_auc"].tolist() == [0.86, 0.84]
    assert per_seed["transfer_cnn_svm_f1"].tolist() == [0.5, 0.5]
    assert "transfer_knn_auc" not in per_seed.columns  # a method the transfer tables lack
    spread = pd.read_csv(art.file("spread.csv")).set_index("quantity")
    assert spread.loc["transfer_lmca_shared_auc", "mean"] == pytest.approx(0.85)
    assert spread.loc["transfer_lmca_shared_auc", "std"] == pytest.approx(pd.Series([0.86, 0.84]).std(), rel=1e-5)  # %.6g
    assert "transfer_key" not in spread.index and spread.loc["lmca_f1", "mean"] == pytest.approx(0.65)
    assert "| transfer_lmca_shared_auc | 0.850 \u00b1 0.014 | 0.840 - 0.860 |  |" in art.file("spread.md").read_text()
    assert "synthetic-to-real table's mean F1 and ROC AUC" in transfer_spread_text(art)


def test_a_transfer_of_another_training_is_not_that_seeds(tmp_path):
    main = _fake_run(tmp_path, 0, 0.70, 0.60, 30.0)
    _fake_run(tmp_path / "seeds" / "1", 1, 0.60, 0.65, 40.0)
    other = _fake_run(tmp_path / "elsewhere", 0, 0.5, 0.5, 10.0)
    assert seeds.transfer_for(tmp_path, main, "doa-rgbd") is None
    _fake_transfer(tmp_path / "elsewhere", other, 0.9)
    assert seeds.transfer_for(tmp_path, main, "doa-rgbd") is None  # another root's training
    mine = _fake_transfer(tmp_path, main, 0.86)
    assert seeds.transfer_for(tmp_path, main, "doa-rgbd").key == mine.key
    # the same train's transfer on a second real folder is that folder's, never mixed into doa-rgbd's spread
    cornell = _fake_transfer(tmp_path, main, 0.5, real="cornell-rgbd")
    assert seeds.transfer_for(tmp_path, main, "doa-rgbd").key == mine.key
    assert seeds.transfer_for(tmp_path, main, "cornell-rgbd").key == cornell.key
    art = seeds.run(_compose(tmp_path, ["seeds.extra=[1]"]))  # seed 1 has none: its cells are empty
    per_seed = pd.read_csv(art.file("seeds.csv"))
    assert per_seed["transfer_lmca_shared_auc"].iloc[0] == 0.86 and pd.isna(per_seed["transfer_lmca_shared_auc"].iloc[1])
    spread = pd.read_csv(art.file("spread.csv")).set_index("quantity")
    assert spread.loc["transfer_lmca_shared_auc", "n_seeds"] == 1
