"""`affordlearn <stage> --help`: every setting with its default and its meaning, from the YAML comments."""

from __future__ import annotations

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from affordlearn.cli import main
from affordlearn.confdoc import stage_help, yaml_comments
from affordlearn.stages import STAGES
from affordlearn.stages._common import CONF_DIR


@pytest.mark.parametrize("stage", list(STAGES))
def test_every_setting_of_every_stage_says_what_it_does(stage):
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        values = OmegaConf.to_container(compose(config_name=stage), resolve=True)
    missing: list[str] = []
    text = stage_help(stage, values, missing)
    assert missing == []
    assert "on_error = \"skip\"  # skip | fail: what a bad item (capture, affordance) does" in text


def test_help_is_grouped_as_the_config_and_exits_0(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["train", "--help"])
    assert stop.value.code == 0
    out = capsys.readouterr().out
    assert "split:\n  n_splits = 25  # stratified random train/test splits per affordance\n" in out
    # the lmca group has no YAML: its meanings are LMCACV's docstring's
    assert "  n_neighbors = 3  # Number k of target neighbours (also the k of the k-NN classifier)\n" in out
    assert "+affordance=<name>" in out
    with pytest.raises(SystemExit):
        main(["predict", "--help"])
    out = capsys.readouterr().out
    assert "  require_labels = false  # predict reads unlabelled captures" in out  # as predict runs it


def test_comments_continue_under_their_key_and_the_files_opening_comment_is_no_key_s(tmp_path):
    path = tmp_path / "x.yaml"
    path.write_text("# about the file\nfirst: 1\n# about second\nsecond: 2\ngroup:       # a group\n"
                    "  leaf: x     # a leaf, said\n              # over two lines\n  other: 3\n")
    assert yaml_comments(path, "p.") == {"p.second": "about second", "p.group": "a group",
                                         "p.group.leaf": "a leaf, said over two lines"}
