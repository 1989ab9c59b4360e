"""Every `affordlearn <stage> ...` command line the README shows composes with Hydra.

A documented key that does not exist (the README once said ``segment.plane_distance_m``) or a
config group option that is not there fails here, not in a newcomer's shell.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

from affordlearn.runs import COMMANDS
from affordlearn.stages import STAGES
from affordlearn.stages._common import CONF_DIR

README = Path(__file__).resolve().parents[1] / "README.md"


def readme_command_lines(text: str) -> list[str]:
    """Command lines from fenced code blocks and inline code spans, split at ``&&``."""
    lines = []
    for block in re.findall(r"```[a-z]*\n(.*?)```", text, flags=re.DOTALL):
        joined = block.replace("\\\n", " ")
        lines += [line.split(" #", 1)[0] for line in joined.splitlines()]
    lines += re.findall(r"`(affordlearn [^`]+)`", re.sub(r"```.*?```", "", text, flags=re.DOTALL))
    commands = []
    for line in lines:
        for part in line.split("&&"):
            part = part.strip()
            words = part.split()
            # not `<stage> --help`, and not a line of output ("affordlearn train: error: ...")
            if part.startswith("affordlearn ") and not words[1].startswith("<") and not words[1].endswith(":"):
                commands.append(part)
    return commands


def overrides_of(command: str) -> tuple[str, list[str]]:
    """(stage, Hydra overrides) of a command line; a sweep keeps its first value."""
    tokens = shlex.split(re.sub(r"<[^>]+>", "PLACEHOLDER", command))[1:]
    stage, overrides = tokens[0], []
    for token in tokens[1:]:
        if token.startswith("-"):
            continue
        key, _, value = token.partition("=")
        if "," in value and not value.startswith("["):
            value = value.split(",")[0]
        if value.startswith("range("):  # a sweep: its first value
            value = value[len("range("):].rstrip(")").split(",")[0] if "," in value else "0"
        overrides.append(f"{key}={value}")
    return stage, overrides


COMMAND_LINES = readme_command_lines(README.read_text())


def test_the_readme_shows_commands_and_they_name_real_stages():
    assert len(COMMAND_LINES) >= 15
    for command in COMMAND_LINES:
        stage = shlex.split(re.sub(r"<[^>]+>", "X", command))[1]
        assert stage in STAGES or stage in COMMANDS or stage.startswith("-"), command


@pytest.mark.parametrize("command", [c for c in COMMAND_LINES if c.split()[1] in STAGES])
def test_every_readme_command_line_composes(command):
    stage, overrides = overrides_of(command)
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        compose(stage, overrides=overrides, return_hydra_config=True)


def test_a_wrong_key_fails_composition():
    stage, overrides = overrides_of("affordlearn segment segment.plane_distance_m=0.01")
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        with pytest.raises(Exception, match="plane_distance_m"):
            compose(stage, overrides=overrides, return_hydra_config=True)


@pytest.mark.parametrize("command", [c for c in COMMAND_LINES if c.split()[1] in STAGES])
def test_every_readme_command_passes_the_stages_preflight(command):
    """What the stage itself checks before any work: a `+key=` typo or a bad value in the README fails here."""
    from affordlearn.config_check import preflight

    stage, overrides = overrides_of(command)
    assert preflight(stage, overrides) is None, command
