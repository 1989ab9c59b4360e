"""``affordlearn <stage> --help``: every setting of the stage with its value and its meaning.

The meaning of a key is the comment beside it in the YAML that sets it (conf/base.yaml, the stage's
conf/<stage>.yaml and the group options its defaults list picks), so it is written once; the
``lmca`` group, which has no YAML (its values are LMCACV's defaults), takes the first sentence of
each parameter in LMCACV's docstring. Settings are grouped as in the config.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any, Mapping

CONF = Path(__file__).resolve().parent / "conf"

_KEY = re.compile(r"^(?P<indent>\s*)(?P<key>[A-Za-z_]\w*)\s*:(?P<rest>.*)$")
_COMMENT = re.compile(r"(?:^|\s)#\s?(?P<text>.*)$")


def yaml_comments(path: Path, prefix: str = "") -> dict[str, str]:
    """Dotted key -> its comment in one YAML file (comment lines aligned under it continue it;
    a key without a comment of its own takes the comment lines just above it)."""
    comments: dict[str, str] = {}
    stack: list[tuple[int, str]] = []
    last, column, above, seen_key = None, None, [], False
    for line in path.read_text().splitlines():
        stripped = line.strip()
        if stripped.startswith("@package") or not stripped:
            last, above = None, []
            continue
        if stripped.startswith("#"):
            text = stripped.lstrip("#").strip()
            if last is not None and column is not None and line.index("#") >= column:
                comments[last] += " " + text
            elif seen_key:  # a file's opening comment is about the file, not its first key
                last, above = None, above + [text]
            continue
        match = _KEY.match(line)
        if match is None:  # a list item or a flow continuation
            last, above = None, []
            continue
        indent, seen_key = len(match["indent"]), True
        while stack and stack[-1][0] >= indent:
            stack.pop()
        stack.append((indent, match["key"]))
        key = prefix + ".".join(k for _, k in stack)
        comment = _COMMENT.search(match["rest"])
        if comment is not None:
            comments[key] = comment["text"].strip()
            last, column = key, line.index("#", len(match["indent"]) + len(match["key"]))
        else:
            if above:
                comments[key] = " ".join(above)
            last, column = None, None
        above = []
    return comments


def lmca_comments() -> dict[str, str]:
    """``lmca.<key>`` -> the first sentence of that parameter in LMCACV's (and LMCA's) docstring."""
    from affordlearn.learn import LMCA, LMCACV

    found: dict[str, str] = {}
    for cls in (LMCACV, LMCA):
        for match in re.finditer(r"^    (\w+) : [^\n]*\n((?:        [^\n]*\n?)+)", cls.__doc__ or "", re.M):
            text = re.sub(r":\w+:`~?([^`]+)`|``([^`]+)``", lambda m: m[1] or m[2], " ".join(match[2].split()))
            found.setdefault(f"lmca.{match[1]}", re.split(r"(?<=\.)\s", text)[0].rstrip("."))
    return found


def _group_files(stage: str) -> list[tuple[Path, str]]:
    """The YAML files a stage's config is composed from, each with its package prefix, in the
    order they are merged (a later file's comment on a key is the one that holds)."""
    from omegaconf import OmegaConf

    top = CONF / f"{stage}.yaml"
    files = [(CONF / "base.yaml", "")]
    for item in OmegaConf.load(top).get("defaults", []):
        if not isinstance(item, Mapping):
            continue
        for group, option in item.items():
            path = CONF / str(group) / f"{option}.yaml"
            if str(group).startswith("override") or not path.is_file():
                continue
            global_ = "@package _global_" in path.read_text().split("\n", 1)[0]
            files.append((path, "" if global_ else f"{str(group).replace('/', '.')}."))
    return files + [(top, "")]  # last, as its `_self_` comes after the groups it sets keys of


def _options(group: str) -> list[str]:
    return sorted(p.stem for p in (CONF / group).glob("*.yaml"))


def _show(value: Any) -> str:
    import json

    return json.dumps(value, default=str) if isinstance(value, (str, list, dict)) else (
        "null" if value is None else str(value).lower() if isinstance(value, bool) else str(value))


def stage_help(stage: str, values: Mapping, missing: list[str] | None = None) -> str:
    """The help text of ``stage`` whose composed config is ``values`` (plain); the settings it has no
    meaning for are appended to ``missing`` (none, when every YAML says what its keys do)."""
    from omegaconf import OmegaConf

    comments = lmca_comments() if "lmca" in values else {}
    for path, prefix in _group_files(stage):
        comments.update(yaml_comments(path, prefix))
    groups = [(str(g), str(o)) for item in OmegaConf.load(CONF / f"{stage}.yaml").get("defaults", [])
              if isinstance(item, Mapping) for g, o in item.items() if (CONF / str(g)).is_dir() and g != "base"]
    lines = [f"affordlearn {stage} [key=value ...]: every setting, its default and what it does", ""]
    if groups or stage in ("train", "evaluate"):
        lines.append("groups (key=<option>):")
        lines += [f"  {g}={o}  options: {', '.join(_options(g))}" for g, o in groups]
        if stage in ("train", "evaluate"):
            lines.append(f"  +affordance=<name>  one affordance only (all when omitted): {', '.join(_options('affordance'))}")
        lines.append("")

    def walk(node: Mapping, prefix: str, depth: int) -> None:
        for key, value in node.items():
            dotted = f"{prefix}{key}"
            nested = isinstance(value, Mapping) and value and any(k.startswith(dotted + ".") for k in comments)
            if nested:
                lines.append("  " * depth + f"{key}:" + (f"  # {comments[dotted]}" if dotted in comments else ""))
                walk(value, dotted + ".", depth + 1)
            else:
                if dotted not in comments and missing is not None:
                    missing.append(dotted)
                lines.append("  " * depth + f"{key} = {_show(value)}" +
                             f"  # {comments.get(dotted, '(no description)')}")

    top = {k: v for k, v in values.items() if k != "hydra"}
    walk({k: v for k, v in top.items() if not isinstance(v, Mapping) or k == "inputs"}, "", 0)
    for key, value in top.items():
        if isinstance(value, Mapping) and key != "inputs":
            lines.append("")
            walk({key: value}, "", 0)
    lines += ["", "Hydra's own flags: --hydra-help; the config as composed: --cfg job"]
    return "\n".join(lines) + "\n"
