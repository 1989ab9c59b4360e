"""Config checked before work: types and ranges of every stage's keys, one line per problem.

:func:`check_config` runs at the start of every stage (``hydra_stage``), and :func:`preflight`
runs in the main process before Hydra starts, on every job of a sweep, so a bad value never
reaches a joblib worker. A problem is an :class:`AffordlearnError` that names the key, the value
and what is allowed: ``split.train_fraction=1.5: must be a number in the open interval (0, 1)``.

The ``lmca`` keys are checked by the estimator that takes them (``LMCACV``'s scikit-learn
parameter constraints), so their ranges are stated once, in ``affordlearn.learn``.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from numbers import Integral, Real
from typing import Any, Callable, Mapping

from omegaconf import DictConfig, ListConfig, OmegaConf

from affordlearn.errors import AffordlearnError


class ConfigError(AffordlearnError):
    """A config value of the wrong type or out of range (exit status 2)."""

    def __init__(self, key: str, value: Any, allowed: str):
        super().__init__(f"{key}={_show(value)}: {allowed}")
        self.key, self.value, self.allowed = key, value, allowed


def _show(value: Any) -> str:
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(_show(v) for v in value) + "]"
    if value is None:
        return "null"
    if isinstance(value, bool):
        return str(value).lower()
    return str(value)


# --------------------------------------------------------------------------------------------
# Checks: each takes the value and returns it or raises ValueError(what is allowed).

def _is_int(value: Any) -> bool:
    return isinstance(value, Integral) and not isinstance(value, bool)


def _is_number(value: Any) -> bool:
    return isinstance(value, Real) and not isinstance(value, bool) and math.isfinite(float(value))


def integer(low: int | None = None, high: int | None = None, also: tuple = ()) -> Callable[[Any], None]:
    if low is not None and high is not None:
        allowed = f"must be an integer from {low} to {high}"
    elif low is not None:
        allowed = f"must be an integer >= {low}"
    else:
        allowed = "must be an integer"
    if also:
        allowed += " or " + " or ".join(_show(a) for a in also)

    def check(value):
        if value in also and _is_int(value) or (value is None and None in also):
            return
        if not _is_int(value) or (low is not None and value < low) or (high is not None and value > high):
            raise ValueError(allowed)
    return check


def number(low: float | None = None, high: float | None = None, open_low: bool = False,
           open_high: bool = False) -> Callable[[Any], None]:
    if low is not None and high is not None:
        kind = "open" if open_low and open_high else "half-open" if open_low or open_high else "closed"
        allowed = (f"must be a number in the {kind} interval {'(' if open_low else '['}{low:g}, "
                   f"{high:g}{')' if open_high else ']'}")
    elif low is not None:
        allowed = f"must be a number {'>' if open_low else '>='} {low:g}"
    else:
        allowed = "must be a finite number"

    def check(value):
        if not _is_number(value):
            raise ValueError(allowed)
        v = float(value)
        if low is not None and (v < low or (open_low and v == low)):
            raise ValueError(allowed)
        if high is not None and (v > high or (open_high and v == high)):
            raise ValueError(allowed)
    return check


def boolean(value):
    if not isinstance(value, bool):
        raise ValueError("must be true or false")


def one_of(*choices: Any) -> Callable[[Any], None]:
    allowed = "must be one of " + ", ".join(_show(c) for c in choices)

    def check(value):
        if isinstance(value, bool) or value not in choices:
            raise ValueError(allowed)
    return check


def one_of_named(module: str, name: str) -> Callable[[Any], None]:
    """:func:`one_of` the choices ``module.name`` defines (a tuple or a dict's keys), where the code that
    takes the value states them once. Imported when checked: a plain import would put that module
    (say evaluation/) into the code digest of every stage, synth's included, through this module."""
    def check(value):
        import importlib

        one_of(*getattr(importlib.import_module(module), name))(value)
    return check


def or_null(check: Callable[[Any], None], meaning: str) -> Callable[[Any], None]:
    """``check``, or null (``meaning``: what null does, said in the message)."""
    def checked(value):
        if value is None:
            return
        try:
            check(value)
        except ValueError as err:
            raise ValueError(f"{err} or null ({meaning})") from None
    return checked


def text_or_null(value):
    if value is not None and not isinstance(value, str):
        raise ValueError("must be a name or null")


def method_id(value, many: bool = False):
    """One of evaluation/methods.py's method ids, or a list of them (imported here only: it loads
    scikit-learn)."""
    from affordlearn.evaluation.methods import METHODS

    check = one_of(*METHODS)
    (list_of(check, f"method ids ({', '.join(METHODS)})") if many else check)(value)


def list_of(item: Callable[[Any], None], what: str, min_length: int = 1) -> Callable[[Any], None]:
    allowed = f"must be a list of {'at least ' + str(min_length) + ' ' if min_length > 1 else ''}{what}"

    def check(value):
        if not isinstance(value, (list, tuple)) or len(value) < min_length:
            raise ValueError(allowed + (" (non-empty)" if min_length == 1 else ""))
        for v in value:
            try:
                item(v)
            except ValueError:
                raise ValueError(allowed) from None
    return check


#: key (dotted) -> check. A key that a stage's config does not have is not checked.
RULES: dict[str, Callable[[Any], None]] = {
    "seed": integer(0),
    "n_jobs": integer(1, also=(-1,)),
    "force": boolean,
    "on_error": one_of("skip", "fail"),
    "split.n_splits": integer(1),
    "split.train_fraction": number(0.0, 1.0, open_low=True, open_high=True),
    "split.cv_folds": integer(2),
    "split.group_by": text_or_null,
    "lmca_shared.group_by": text_or_null,
    "lmca_shared.max_shift_auc": number(0.5, 1.0),
    "lmca_shared.cnn_components": integer(0),
    "lmca_shared.shift_folds": integer(2),
    "lmca_shared.shift_layouts": integer(1),
    "method": method_id,
    "methods": lambda value: method_id(value, many=True),
    "features.fit_sample": or_null(integer(1), "every capture"),
    "evaluate.knn_neighbors": integer(1),
    "evaluate.pca_max_components": integer(0),
    "evaluate.svm_c": number(0.0, open_low=True),
    "evaluate.svm_loss": one_of("squared_hinge", "hinge"),
    "evaluate.ablation_dims": list_of(integer(1), "integers >= 1"),
    "ingest.layout": one_of("folder", "bop"),
    "ingest.labels": one_of("file", "category", "parts"),
    "segment.mask_source": one_of("auto", "plane", "dataset"),
    "segment.table_surface": one_of("quadratic", "plane"),
    "associate.estimator": one_of_named("affordlearn.analysis.association", "SHRINKAGE_ESTIMATORS"),
    "associate.divergence": one_of_named("affordlearn.analysis.association", "DIVERGENCES"),
    "synth.plan.min_per_type": integer(1),
    "shards": integer(1),
    "shard": integer(0, also=(None,)),
}


# --------------------------------------------------------------------------------------------

def _plain(cfg: Any) -> Any:
    if isinstance(cfg, (DictConfig, ListConfig)):
        return OmegaConf.to_container(cfg, resolve=True)
    return cfg


def _lookup(tree: Mapping, dotted: str) -> tuple[bool, Any]:
    node: Any = tree
    for part in dotted.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return False, None
        node = node[part]
    return True, node


_SKLEARN_MESSAGE = re.compile(r"The '(?P<name>\w+)' parameter of \w+ must be (?P<allowed>.*)\. Got .* instead\.$", re.S)


def check_lmca(lmca: Mapping[str, Any], prefix: str = "lmca") -> None:
    """The ``lmca`` group against ``LMCACV``'s own parameter constraints (and its grid rule)."""
    from sklearn.utils._param_validation import InvalidParameterError

    from affordlearn.learn import LMCACV

    names = ("n_components", "n_neighbors", "max_iter", "cv_max_iter", "tol", "n_lams", "eps", "selection")
    params = {k: lmca[k] for k in names if k in lmca}
    for grid in ("cs", "lams"):
        if grid not in lmca or (grid == "lams" and lmca[grid] is None):
            continue  # lams=None: LMCACV builds its grid down from lam_max (n_lams, eps)
        values = lmca[grid]
        # LMCACV.fit's rule for its grids: a non-empty sequence of finite values >= 0
        if (not isinstance(values, (list, tuple)) or not values
                or not all(_is_number(v) and float(v) >= 0 for v in values)):
            raise ConfigError(f"{prefix}.{grid}", values, "must be a non-empty list of finite numbers >= 0")
        params[grid] = values
    try:
        LMCACV(**params)._validate_params()
    except InvalidParameterError as err:
        match = _SKLEARN_MESSAGE.match(str(err))
        if match is None:
            raise AffordlearnError(f"{prefix}: {err}") from None
        name = match["name"]
        raise ConfigError(f"{prefix}.{name}", lmca.get(name), f"must be {match['allowed']}") from None
    except TypeError as err:  # an argument LMCACV does not take
        raise AffordlearnError(f"{prefix}: {err}") from None


def check_config(cfg: Any) -> None:
    """Raise :class:`ConfigError` for the first key of ``cfg`` with a bad type or value."""
    try:
        tree = _plain(cfg)
    except Exception as err:  # e.g. an interpolation that does not resolve
        raise AffordlearnError(f"config: {str(err).splitlines()[0]}") from None
    for key, check in RULES.items():
        present, value = _lookup(tree, key)
        if not present:
            continue
        try:
            check(value)
        except ValueError as err:
            raise ConfigError(key, value, str(err)) from None
    if isinstance(tree.get("lmca"), Mapping):
        check_lmca(tree["lmca"])
    if tree.get("shard") is not None and tree["shard"] >= tree.get("shards", 1):
        raise ConfigError("shard", tree["shard"], f"must be below shards={tree.get('shards', 1)} (0..shards-1)")


def _kind(value: Any) -> str | None:
    """The kind of a default value that a given value must match, or None (anything goes)."""
    if isinstance(value, bool):
        return "bool"
    if _is_int(value):
        return "int"
    if isinstance(value, Real):
        return "number"
    if isinstance(value, (list, tuple)):
        return "list"
    if isinstance(value, Mapping):
        return "mapping"
    if isinstance(value, str):
        return "text"
    return None  # null: an optional value, given as anything


_KIND_ALLOWED = {"bool": "must be true or false", "int": "must be an integer", "number": "must be a number",
                 "list": "must be a list", "mapping": "must be a group of keys",
                 "text": "must be text (quote a number: key='123')"}


def check_types(tree: Mapping, defaults: Mapping, prefix: str = "") -> None:
    """Every value of ``tree`` has the kind of the stage's default for the same key.

    Keys the defaults do not have (``+key=...`` additions, optional groups) are not checked here,
    nor null where :data:`RULES` has the key (its rule says whether null is allowed).
    """
    for key, default in defaults.items():
        if key not in tree or key == "hydra":
            continue
        value, name = tree[key], f"{prefix}{key}"
        if value is None and name in RULES:
            continue
        kind = _kind(default)
        if kind == "mapping" and isinstance(value, Mapping):
            check_types(value, default, f"{name}.")
            continue
        ok = (kind is None or (kind == "bool" and isinstance(value, bool))
              or (kind == "int" and _is_int(value))
              or (kind == "number" and (_is_int(value) or _is_number(value)))
              or (kind == "list" and isinstance(value, (list, tuple)))
              or (kind == "mapping" and isinstance(value, Mapping))
              or (kind == "text" and isinstance(value, str)))
        if not ok:
            raise ConfigError(name, value, f"{_KIND_ALLOWED[kind]} (default {_show(default)})")


# --------------------------------------------------------------------------------------------
# Before Hydra: compose every job of the command line and check it, in this process.

#: Hydra flags after which the stage does no work (help, printing the config, completion).
_NO_WORK_FLAGS = ("-h", "--help", "--hydra-help", "--info", "-i", "--cfg", "-c", "--shell-completion", "-sc",
                  "--version", "--resolve", "--package", "-p", "--experimental-rerun")
_MULTIRUN_FLAGS = ("-m", "--multirun")


def hydra_message(err: Exception) -> str:
    """One line from a Hydra composition or override-parsing error."""
    lines = [line.strip() for line in str(err).splitlines() if line.strip()]
    head = lines[0] if lines else type(err).__name__
    if "Available options in" in str(err):
        text = str(err)
        group = re.search(r"Available options in '([^']*)'", text)
        options = re.findall(r"^\t(\S+)$", text.split("Config search path:")[0], re.M)
        if group:
            head += f"; available options in '{group[1]}': {', '.join(options)}"
    cause = err.__cause__
    if cause is not None:
        cause_line = str(cause).strip().splitlines()[0] if str(cause).strip() else type(cause).__name__
        head = head.rstrip(".") + f": {cause_line}"
        # Hydra's hint "to append to your config use +key=value" is left out: a typo is no setting to add.
    return head


def preflight(stage: str, argv: list[str]) -> str | None:
    """The one-line problem with ``argv`` for ``stage`` (config typo or bad value), or None.

    Every job of a sweep (``-m a=1,2``) is composed and checked here, before any work starts.
    Command lines that only ask Hydra for help or to print the config are left to Hydra.
    """
    if any(arg in _NO_WORK_FLAGS or arg.split("=")[0] in ("--config-path", "-cp", "--config-name", "-cn",
                                                          "--config-dir", "-cd") for arg in argv):
        return None
    overrides = [arg for arg in argv if arg not in _MULTIRUN_FLAGS]
    if any(arg.startswith("-") for arg in overrides):
        return None  # a Hydra flag this check does not know: Hydra reports it
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    from affordlearn.stages._common import CONF_DIR

    try:
        from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
        from hydra.core.override_parser.overrides_parser import OverridesParser

        parsed = OverridesParser.create().parse_overrides(overrides)
        if any(arg in _MULTIRUN_FLAGS for arg in argv):
            jobs = [job for batch in BasicSweeper.split_arguments(parsed, None) for job in batch]
        else:
            jobs = [overrides]
    except (HydraException, OmegaConfBaseException) as err:
        for arg in overrides:  # name the override that does not parse
            try:
                OverridesParser.create().parse_overrides([arg])
            except (HydraException, OmegaConfBaseException):
                return f"override '{arg}': {hydra_message(err)}"
        return hydra_message(err)
    except Exception:  # pragma: no cover - a sweep syntax the basic sweeper cannot expand
        jobs = [overrides]
    if GlobalHydra.instance().is_initialized():  # left over from an earlier stage run in this process
        GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        defaults = _plain(compose(config_name=stage))
        for job in jobs:
            try:
                cfg = compose(config_name=stage, overrides=list(job))
            except (HydraException, OmegaConfBaseException) as err:
                return hydra_message(err)
            groups = [arg for arg in job if _selects_group(arg)]
            known = _plain(compose(config_name=stage, overrides=groups)) if groups else defaults
            unknown = unknown_key(_plain(cfg), known)
            if unknown is not None:
                return unknown
            try:
                check_config(cfg)
                check_types(_plain(cfg), defaults)
            except AffordlearnError as err:
                return str(err)
    return None


def _selects_group(override: str) -> bool:
    """Whether an override picks a config group's option (``+affordance=stirring``, ``ingest=umd``,
    ``hydra/launcher=joblib``): the keys that option brings are settings of the stage too."""
    from affordlearn.stages._common import CONF_DIR

    key = override.split("=", 1)[0].lstrip("+~")
    return key.startswith("hydra") or bool(key) and (Path(CONF_DIR) / key.replace(".", "/")).is_dir()


def unknown_key(tree: Mapping, known: Mapping, prefix: str = "") -> str | None:
    """The one-line refusal of the first key of ``tree`` that ``known`` (the stage's config with the
    groups the command line picks) does not have, or None. Hydra refuses ``split.grup_by=x`` itself;
    ``+split.grup_by=x`` and ``++split.grup_by=x`` would add the typo and train with the defaults."""
    for key, value in tree.items():
        if key == "hydra":
            continue
        if key not in known:
            siblings = ", ".join(sorted(str(k) for k in known if k != "hydra"))
            where = f"the keys of {prefix.rstrip('.')}" if prefix else "the top-level keys"
            return (f"{prefix}{key}: no such setting ({where}: {siblings}); `+` adds only a config group's option, "
                    "such as +affordance=<name>")
        if isinstance(value, Mapping) and isinstance(known[key], Mapping):
            found = unknown_key(value, known[key], f"{prefix}{key}.")
            if found is not None:
                return found
    return None
