"""Content-addressed artifact store (SPEC section 2).

Every stage writes one folder ``<outputs_root>/<stage>/<key>/``. The key is a short hash of the
stage's effective config (runtime-only keys such as ``n_jobs`` excluded), the keys of its input
artifacts, the package version and the source of the code the stage runs (:func:`code_digest`:
every affordlearn module the stage's module imports, transitively), so the same inputs, config
and code always land in the same place, a complete artifact can be reused, and an edit to the
code is never hidden by a cached artifact. Input keys carry the code of upstream stages along.

"The latest" artifact of a stage is the one a command most recently built *or reused*
(:func:`mark_used`), so ``extract captures=A && train`` trains on A even when A's features were
built long ago. Every other default input follows lineage, not recency (:func:`resolve_input`):
the analysis stages take what was made from their train (:func:`made_from`), transfer and
predict a model trained on synthetic captures, and an ambiguous default is refused.

A folder is *complete* when its ``manifest.json`` exists with ``"status": "complete"``. The
manifest is written last, atomically, inside a staging folder that is renamed into place only
when everything is written: a stage killed at any point leaves a staging folder (ignored, and
cleaned on the next run) but never a folder that a later run takes for complete.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import json
import logging
import os
import platform
import shutil
import sys
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, Mapping

from affordlearn import __version__
from affordlearn.determinism import machine_fingerprint
from affordlearn.errors import AffordlearnError, ItemError

log = logging.getLogger("affordlearn.artifacts")

MANIFEST = "manifest.json"
STAGING_PREFIX = ".staging-"
KEY_LENGTH = 12

PACKAGE_ROOT = Path(__file__).resolve().parent
USED_DIR = ".used"

#: Config keys that change how a stage runs but never what it produces.
RUNTIME_KEYS = frozenset({"n_jobs", "force", "outputs_root", "on_error", "inputs", "progress"})


@dataclass(frozen=True)
class Artifact:
    """A complete artifact folder."""

    stage: str
    key: str
    path: Path
    manifest: dict = field(repr=False, compare=False)

    def file(self, relative: str) -> Path:
        """Path of a file inside the artifact; a clear error when it is missing."""
        p = self.path / relative
        if not p.exists():
            raise AffordlearnError(f"{p}: missing from {self.stage} artifact {self.key}")
        return p

    @property
    def config(self) -> dict:
        return self.manifest.get("config", {})


def _plain(obj: Any) -> Any:
    """Turn OmegaConf nodes (and tuples, paths) into plain JSON-able Python objects."""
    from omegaconf import DictConfig, ListConfig, OmegaConf

    if isinstance(obj, (DictConfig, ListConfig)):
        return OmegaConf.to_container(obj, resolve=True)
    if isinstance(obj, Mapping):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, Path):
        return str(obj)
    return obj


def effective_config(config: Mapping) -> dict:
    """The config that defines an artifact: plain values, runtime-only keys dropped."""
    plain = _plain(config)

    def strip(node):
        if isinstance(node, dict):
            return {k: strip(v) for k, v in sorted(node.items()) if k not in RUNTIME_KEYS}
        if isinstance(node, list):
            return [strip(v) for v in node]
        return node

    return strip(plain)


def _module_file(package_root: Path, module: str) -> Path | None:
    """The source file of ``affordlearn.<...>`` under ``package_root`` (a package's __init__.py)."""
    parts = module.split(".")[1:]
    base = package_root.joinpath(*parts) if parts else package_root
    if (base / "__init__.py").is_file():
        return base / "__init__.py"
    if base.with_suffix(".py").is_file():
        return base.with_suffix(".py")
    return None


@functools.lru_cache(maxsize=None)
def _imports_in_source(source: str, filename: str, here: str, package: str) -> frozenset[str]:
    """The ``package`` modules a source imports anywhere (top level or inside functions; ``here``: the
    package relative imports start from), parsed once per source text: every stage's key walks most
    of the package, and parsing it again for each stage and artifact cost seconds. Keyed by the text
    itself, so an edited file is parsed anew."""
    tree = ast.parse(source, filename=filename)
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base_parts = here.split(".")
                base_parts = base_parts[: len(base_parts) - (node.level - 1)]
                base = ".".join(base_parts + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            found.add(base)
            # ``from affordlearn.geometry import segment_folder`` imports the submodule segment_folder.
            found.update(f"{base}.{alias.name}" for alias in node.names)
    return frozenset(m for m in found if m == package or m.startswith(package + "."))


def module_closure(module: str, package_root: Path = PACKAGE_ROOT) -> list[Path]:
    """Source files of ``module`` and every affordlearn module it imports, transitively (sorted).

    Parent packages count too (importing ``a.b.c`` runs ``a/__init__.py`` and ``a/b/__init__.py``).
    """
    package = module.split(".")[0]
    seen: dict[str, Path] = {}
    todo = [module]
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        path = _module_file(package_root, name)
        if path is None:  # a name imported from a module (a function), not a module itself
            continue
        seen[name] = path
        parts = name.split(".")
        todo.extend(".".join(parts[:i]) for i in range(1, len(parts)))
        here = name if path.name == "__init__.py" else name.rpartition(".")[0]
        todo.extend(_imports_in_source(path.read_text(), str(path), here, package))
    return sorted(set(seen.values()))


@functools.lru_cache(maxsize=None)
def code_digest(stage: str, package_root: Path = PACKAGE_ROOT) -> str:
    """Hash of the source a stage runs: its module ``affordlearn.stages.<stage>`` and its imports.

    A stage without a module of its own hashes the whole package tree. Editing a function in
    ``features/`` changes the digest of ``features`` (and, through input keys, of everything
    downstream) but not of ``synth``, ``ingest`` or ``segment``, which never import it.
    """
    package_root = Path(package_root)
    files = module_closure(f"affordlearn.stages.{stage}", package_root)
    if not files:
        files = sorted(package_root.rglob("*.py"))
    h = hashlib.sha256()
    for path in files:
        h.update(path.relative_to(package_root).as_posix().encode() + b"\0")
        h.update(hashlib.sha256(path.read_bytes()).digest())
    return h.hexdigest()[:KEY_LENGTH]


def check_code_unchanged(stage: str, package_root: Path = PACKAGE_ROOT) -> None:
    """Refuse to finish a stage whose source changed while it ran.

    The key (and the manifest) name the code digest taken when the stage started; a checkout
    edited, merged into or switched during a long build would otherwise leave an artifact whose
    key claims code it did not run, and a later run of either version would trust it.
    """
    started = code_digest(stage, Path(package_root))
    now = code_digest.__wrapped__(stage, Path(package_root))
    if now != started:
        raise AffordlearnError(
            f"{stage}: affordlearn's source under {package_root} changed while the stage ran (code digest "
            f"{started} at the start, {now} at the end); nothing was written: rerun it on a checkout "
            "nothing edits meanwhile"
        )


def compute_key(stage: str, config: Mapping, inputs: Mapping[str, "Artifact"],
                package_root: Path = PACKAGE_ROOT) -> str:
    """Short hash over (stage, effective config, input keys, package version, stage's code)."""
    payload = {
        "stage": stage,
        "config": effective_config(config),
        "inputs": {name: art.key for name, art in sorted(inputs.items())},
        "version": __version__,
        "code": code_digest(stage, Path(package_root)),
    }
    blob = json.dumps(payload, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:KEY_LENGTH]


def sha256_file(path: Path, chunk: int = 1 << 20) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while block := f.read(chunk):
            h.update(block)
    return h.hexdigest()


def write_json_atomic(path: Path, data: Any) -> None:
    """Write JSON through a temp file and rename, so readers never see half a file."""
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    with open(tmp, "w") as f:
        json.dump(data, f, indent=2, sort_keys=False, default=str)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def read_manifest(folder: Path) -> dict | None:
    """The manifest of a folder if it is a complete artifact, else None."""
    m = folder / MANIFEST
    if not m.is_file():
        return None
    try:
        data = json.loads(m.read_text())
    except (OSError, json.JSONDecodeError):
        return None
    return data if data.get("status") == "complete" else None


def load(outputs_root: str | Path, stage: str, key: str) -> Artifact:
    """The complete artifact ``<outputs_root>/<stage>/<key>``, or a clear error."""
    folder = Path(outputs_root) / stage / str(key)
    manifest = read_manifest(folder)
    if manifest is None:
        raise AffordlearnError(f"{folder}: no complete {stage} artifact with key {key}")
    return Artifact(stage, str(key), folder, manifest)


def load_reference(outputs_root: str | Path, ref: Mapping) -> Artifact:
    """Load a manifest input reference, preferring ``outputs_root`` and falling back to its recorded path."""
    try:
        return load(outputs_root, ref["stage"], ref["key"])
    except AffordlearnError:
        recorded = Path(str(ref.get("path", "")))
        manifest = read_manifest(recorded) if recorded.name else None
        if manifest is None:
            raise
        return Artifact(ref["stage"], ref["key"], recorded, manifest)


def walk_inputs(outputs_root: str | Path, roots: Iterable[Artifact],
                on_missing: Callable[[AffordlearnError], None] | None = None) -> Iterator[Artifact]:
    """Every artifact reachable from ``roots`` through manifest inputs, breadth first, each once.

    An input whose artifact cannot be loaded raises, or is passed to ``on_missing`` and skipped.
    """
    queue: deque[Artifact] = deque()
    seen: set[tuple[str, str]] = set()
    for art in roots:
        if (art.stage, art.key) not in seen:
            seen.add((art.stage, art.key))
            queue.append(art)
    while queue:
        current = queue.popleft()
        yield current
        for ref in (current.manifest.get("inputs") or {}).values():
            ident = (ref.get("stage"), ref.get("key"))
            if None in ident or ident in seen:
                continue
            seen.add(ident)
            try:
                queue.append(load_reference(outputs_root, ref))
            except AffordlearnError as err:
                if on_missing is None:
                    raise
                on_missing(err)


def upstream(outputs_root: str | Path, art: Artifact, stage: str) -> Artifact:
    """The artifact of ``stage`` that ``art`` was (transitively) built from, via manifest inputs.

    Following the chain rather than taking the latest artifact keeps, e.g., the colour images
    and per-point codes consistent with the features the transforms were trained on.
    """
    for current in walk_inputs(outputs_root, [art]):
        if current.stage == stage:
            return current
    raise AffordlearnError(
        f"{art.path / MANIFEST}: {art.stage} artifact {art.key} was not built from any {stage} artifact"
    )


def mark_used(art: Artifact) -> None:
    """Record that a command just built or reused ``art`` (what "the latest" means).

    The mark lives beside the artifacts (``<stage>/.used/<key>``, its mtime), never inside one,
    so an artifact's bytes stay the same however often it is reused.
    """
    used = art.path.parent / USED_DIR
    try:
        used.mkdir(exist_ok=True)
        (used / art.key).write_text(f"{time.time():.6f}\n")
    except OSError as err:  # a read-only outputs root: reuse still works, "latest" falls back to finish time
        log.debug("%s: cannot mark %s used (%s)", used, art.key, err)


def last_used(art: Artifact) -> float:
    """When a command last built or reused ``art`` (unix time; its finish time if never marked)."""
    finished = float(art.manifest.get("timings", {}).get("finished_unix", 0.0))
    try:
        return max(finished, float((art.path.parent / USED_DIR / art.key).read_text()))
    except (OSError, ValueError):
        return finished


def complete_artifacts(outputs_root: str | Path, stage: str, purpose: bool = False) -> list[Artifact]:
    """Every complete artifact of ``stage`` (without ``purpose`` ones unless asked), most recently used first."""
    root = Path(outputs_root) / stage
    if not root.is_dir():
        return []
    found = []
    for folder in sorted(root.iterdir()):
        if not folder.is_dir() or folder.name.startswith("."):
            continue
        manifest = read_manifest(folder)
        if manifest is None or (bool(manifest.get("purpose")) and not purpose):
            continue
        found.append(Artifact(stage, folder.name, folder, manifest))
    return sorted(found, key=last_used, reverse=True)


def find_latest(outputs_root: str | Path, stage: str) -> Artifact | None:
    """The complete artifact of ``stage`` that a command most recently built or reused, or None.

    Artifacts written for a purpose (``purpose=predict``: the extract of new captures) are not
    candidates: after a prediction, ``affordlearn train`` still trains on the labelled features.
    """
    found = complete_artifacts(outputs_root, stage)
    return found[0] if found else None


def built_from_artifact(outputs_root: str | Path, art: Artifact, source: Artifact) -> bool:
    """Whether ``art`` is ``source`` or was (transitively) built from it."""
    try:
        return upstream(outputs_root, art, source.stage).key == source.key
    except AffordlearnError:
        return False


def made_from(outputs_root: str | Path, stage: str, sources: Artifact | Iterable[Artifact]) -> list[Artifact]:
    """Every complete ``stage`` artifact made (transitively) from one of ``sources`` (e.g. "the
    transfer artifacts of train T"), most recently used first: the one lookup of the kind."""
    sources = [sources] if isinstance(sources, Artifact) else list(sources)
    return [art for art in complete_artifacts(outputs_root, stage)
            if any(built_from_artifact(outputs_root, art, source) for source in sources)]


def real_dataset(transfer: Artifact) -> str:
    """The labelled captures a transfer artifact scored (its real features' dataset)."""
    recorded = (transfer.manifest.get("inputs") or {}).get("features", {}).get("dataset")
    return str(recorded or transfer.manifest.get("notes", {}).get("captures") or "the real captures")


def failure(art: Artifact) -> str | None:
    """Why ``art`` may not be another stage's input (None: it may): a train artifact that trained
    no affordance stays complete (its results.csv says why) but is never an input."""
    counts = art.manifest.get("counts") or {}
    if art.stage != "train" or counts.get("trainable_affordances", 1):
        return None
    reasons = {s["item"]: s["reason"] for s in (art.manifest.get("skipped") or {}).get("items", [])}
    detail = "; ".join(f"{a}: {reasons.get(a, 'not trained')}" for a in art.config.get("affordances", []))
    return f"train artifact {art.key}: no affordance could be trained ({detail or 'none to train'})"


def is_synthetic(outputs_root: str | Path, art: Artifact) -> bool:
    """Whether ``art`` was made from synthetic captures (a synth artifact upstream)."""
    return dataset_of(outputs_root, art).startswith("synth ")


def default_settings(art: Artifact, given: Mapping | None = None) -> bool:
    """Whether ``art`` was made with the settings this command gives: every key the artifact records
    holds the command's own value of that key (``given``, e.g. ``seed``), else, when its stage's
    config has the key, the value conf/<stage>.yaml gives it."""
    expected = effective_config(stage_defaults(art.stage))
    expected.update({k: v for k, v in effective_config(given or {}).items() if k in art.config})
    return all(expected[k] == v for k, v in art.config.items() if k in expected)


@functools.lru_cache(maxsize=None)
def stage_defaults(stage: str) -> dict:
    """conf/<stage>.yaml composed without overrides, as plain values ({} for a stage without one)."""
    from affordlearn.stages._common import CONF_DIR, compose_config  # which also registers the lmca group

    return _plain(compose_config(stage)) if (Path(CONF_DIR) / f"{stage}.yaml").is_file() else {}


def _describe(outputs_root: str | Path, art: Artifact, given: Mapping | None) -> str:
    settings = "default settings" if default_settings(art, given) else "other settings"
    return f"{art.key} ({dataset_of(outputs_root, art)}, {settings})"


def resolve_input(cfg: Mapping, stage: str, required: bool = True, built_from: Artifact | None = None,
                  synthetic: bool = False, option: str | None = None) -> Artifact | None:
    """The input artifact of ``stage``: the lineage rule (docs/ARCHITECTURE.md, "Default inputs").

    A key given (``cfg.inputs.<stage>``, or ``cfg.<option>`` such as predict's ``model``) is used
    as is, checked against ``built_from``. Without one: with neither ``built_from`` nor
    ``synthetic``, the artifact the last command built or reused (``extract captures=A && train``
    trains on A); with ``built_from``, the artifacts made from it (the analysis stages of one
    train); with ``synthetic``, those made from synthetic captures (the model transfer and
    predict score). A failed artifact (:func:`failure`) is never taken: the stage refuses,
    naming why. Among several candidates the one with the stage's default settings is taken; when
    that is not exactly one, the stage refuses, naming the candidates and the override.
    """
    outputs_root = cfg.get("outputs_root", "outputs")
    inputs = cfg.get("inputs") or {}
    override = option or f"inputs.{stage}"
    key = (cfg.get(option) if option else None) or (inputs.get(stage) if hasattr(inputs, "get") else None)
    if key:
        art = load(outputs_root, stage, str(key))
        if built_from is not None and not built_from_artifact(outputs_root, art, built_from):
            raise AffordlearnError(
                f"{art.path / MANIFEST}: {override}={key} was not built from {built_from.stage} "
                f"artifact {built_from.key} (mixed inputs); pass {stage} artifacts of one run")
    elif built_from is None and not synthetic:
        art = find_latest(outputs_root, stage)
        if art is None:
            return _none_found(outputs_root, stage, "", required)
    else:
        lineage = (f" made from {built_from.stage} artifact {built_from.key}" if built_from is not None
                   else " made from synthetic captures")
        found = made_from(outputs_root, stage, built_from) if built_from is not None else complete_artifacts(outputs_root, stage)
        if synthetic:
            found = [a for a in found if is_synthetic(outputs_root, a)]
        usable = [a for a in found if failure(a) is None]
        if not usable:
            if found and required:
                raise AffordlearnError(f"{found[0].path}: {failure(found[0])}; give another with {override}=<key>")
            return _none_found(outputs_root, stage, lineage, required, override)
        art = choose(outputs_root, stage, usable, lineage, override, given=cfg)
    why = failure(art)
    if why is not None:
        raise AffordlearnError(f"{art.path}: {why}; give another with {override}=<key>")
    return art


def _none_found(outputs_root, stage: str, lineage: str, required: bool, override: str | None = None) -> None:
    if required:
        name = f" (or name another: {override}=<key>)" if override else ""
        raise AffordlearnError(
            f"{Path(outputs_root) / stage}: no complete {stage} artifact{lineage}; run `affordlearn {stage}` first{name}")
    return None


def choose(outputs_root: str | Path, stage: str, candidates: list[Artifact], lineage: str, override: str,
           given: Mapping | None = None) -> Artifact:
    """The one of ``candidates`` (same lineage) to take by default: the only one, else the only one
    with the default settings (:func:`default_settings`: the command's ``given`` values, else the
    YAML's); otherwise the one-line refusal naming them and ``override`` (a key such as
    ``inputs.transfer``, or the whole remedy when it has a space)."""
    if len(candidates) == 1:
        return candidates[0]
    default = [a for a in candidates if default_settings(a, given)]
    if len(default) == 1:
        return default[0]
    raise AffordlearnError(
        f"{Path(outputs_root) / stage}: {len(candidates)} {stage} artifacts{lineage}, "
        f"{'none' if not default else len(default)} with the default settings: "
        + ", ".join(_describe(outputs_root, a, given) for a in candidates)
        + (f"; {override}" if " " in override else f"; choose one with {override}=<key>"))


def dataset_of(outputs_root: str | Path, art: Artifact) -> str:
    """The dataset an artifact was made from: "synth <key>" or the capture folder of its ingest."""
    if art.stage == "synth":
        return f"synth {art.key}"
    try:
        ingest = art if art.stage == "ingest" else upstream(outputs_root, art, "ingest")
    except AffordlearnError:
        try:
            return f"synth {upstream(outputs_root, art, 'synth').key}"
        except AffordlearnError:
            return "none"
    synth = (ingest.manifest.get("inputs") or {}).get("synth")
    if synth and synth.get("key"):
        return f"synth {synth['key']}"
    dataset = ingest.path / "dataset.json"
    try:
        return str(json.loads(dataset.read_text()).get("root"))
    except (OSError, ValueError):
        return f"ingest {ingest.key}"


def describe_inputs(outputs_root: str | Path, inputs: Mapping[str, Artifact]) -> dict[str, dict]:
    """Manifest record of a stage's inputs: stage, key, path and dataset of each."""
    return {name: {"stage": a.stage, "key": a.key, "path": str(a.path), "dataset": dataset_of(outputs_root, a)}
            for name, a in inputs.items()}


class Staging:
    """The folder a stage writes into, plus what goes into its manifest."""

    def __init__(self, stage: str, key: str, folder: Path, on_error: str = "skip"):
        self.stage = stage
        self.key = key
        self.dir = folder
        self.on_error = on_error
        self.skipped: list[dict[str, str]] = []
        self.notes: dict[str, Any] = {}
        self.counts: dict[str, Any] = {}
        self.log = logging.getLogger(f"affordlearn.{stage}")

    def skip(self, item: str, reason: str) -> None:
        """Record a skipped item; with ``on_error=fail`` stop the stage instead."""
        if self.on_error == "fail":
            raise ItemError(item, reason)
        self.log.warning("skipped %s: %s", item, reason)
        self.skipped.append({"item": str(item), "reason": str(reason)})

    def note(self, key: str, value: Any) -> None:
        """Add a fact to the manifest (e.g. how codebooks were fitted)."""
        self.notes[key] = _plain(value)

    def count(self, **counts: Any) -> None:
        self.counts.update(_plain(counts))


def _library_versions() -> dict[str, str]:
    versions = {"python": platform.python_version(), "affordlearn": __version__}
    for name in ("numpy", "scipy", "sklearn", "open3d", "cv2", "hydra", "pandas", "matplotlib"):
        mod = sys.modules.get(name)
        if mod is not None:
            versions[name] = str(getattr(mod, "__version__", "unknown"))
    return versions


def _write_hydra_record(folder: Path, cfg: Mapping) -> None:
    """Hydra's own ``.hydra/`` record belongs inside the artifact it produced (SPEC section 2)."""
    from hydra.core.hydra_config import HydraConfig
    from omegaconf import OmegaConf

    hydra_dir = folder / ".hydra"
    hydra_dir.mkdir(exist_ok=True)
    try:
        (hydra_dir / "config.yaml").write_text(OmegaConf.to_yaml(cfg))
    except Exception:
        (hydra_dir / "config.yaml").write_text(json.dumps(_plain(cfg), indent=2, default=str))
    if HydraConfig.initialized():
        hc = HydraConfig.get()
        (hydra_dir / "overrides.yaml").write_text(OmegaConf.to_yaml(list(hc.overrides.task)))
        (hydra_dir / "hydra.yaml").write_text(OmegaConf.to_yaml(hc))


def _clean_stale_staging(stage_root: Path) -> None:
    """Remove staging folders of dead runs (their pid no longer exists)."""
    for folder in stage_root.glob(f"{STAGING_PREFIX}*"):
        try:
            pid = int(folder.name.rsplit("-", 1)[-1])
        except ValueError:
            continue
        if pid == os.getpid() or _pid_alive(pid):
            continue
        shutil.rmtree(folder, ignore_errors=True)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def produce(
    cfg: Mapping,
    stage: str,
    *,
    config: Mapping,
    inputs: Mapping[str, Artifact] | None = None,
    build: Callable[[Staging], None],
) -> Artifact:
    """Reuse the complete artifact for (stage, config, inputs), or build it atomically.

    Parameters
    ----------
    cfg : mapping
        The stage's whole Hydra config (for ``outputs_root``, ``force``, ``on_error``).
    stage : str
        Stage name; the artifact goes to ``<outputs_root>/<stage>/<key>/``.
    config : mapping
        The part of the config that defines this artifact (hashed into the key).
    inputs : mapping of name -> Artifact
        The input artifacts (their keys are hashed into the key).
    build : callable(Staging)
        Writes the stage's files into ``staging.dir``.
    """
    inputs = dict(inputs or {})
    outputs_root = Path(cfg.get("outputs_root", "outputs"))
    # ``purpose`` (e.g. "predict": featurising new, unlabelled captures) keeps an artifact out of
    # the "latest <stage>" lookup of later stages; it is part of the key only when set.
    purpose = cfg.get("purpose")
    if purpose:
        config = {**config, "purpose": str(purpose)}
    package_root = PACKAGE_ROOT  # read at call time (a test points it at a copy of the package)
    key = compute_key(stage, config, inputs, package_root=package_root)
    stage_root = outputs_root / stage
    final = stage_root / key
    force = bool(cfg.get("force", False))

    described = describe_inputs(outputs_root, inputs)
    for name, ref in described.items():
        label = name if name == ref["stage"] else f"{name} ({ref['stage']})"
        log.info("%s: input %s %s (dataset: %s)", stage, label, ref["key"], ref["dataset"])

    existing = read_manifest(final)
    if existing is not None and not force:
        log.info("%s: reusing complete artifact %s (force=true reruns)", stage, final)
        art = Artifact(stage, key, final, existing)
        skipped = (existing.get("skipped") or {}).get("items") or []
        if skipped and str(cfg.get("on_error", "skip")) == "fail":  # as a new run would have failed
            raise AffordlearnError(
                f"{final}: on_error=fail but this reused {stage} artifact skipped {len(skipped)} item(s), e.g. "
                f"{skipped[0].get('item')}: {skipped[0].get('reason')}")
        if not purpose:
            mark_used(art)
        return art

    stage_root.mkdir(parents=True, exist_ok=True)
    _clean_stale_staging(stage_root)
    staging_dir = stage_root / f"{STAGING_PREFIX}{key}-{os.getpid()}"
    if staging_dir.exists():
        shutil.rmtree(staging_dir)
    staging_dir.mkdir()
    staging = Staging(stage, key, staging_dir, on_error=str(cfg.get("on_error", "skip")))

    file_handler = logging.FileHandler(staging_dir / f"{stage}.log")
    from affordlearn.logs import FORMAT

    file_handler.setFormatter(logging.Formatter(FORMAT))
    pkg_logger = logging.getLogger("affordlearn")
    pkg_logger.addHandler(file_handler)
    started = time.time()
    log.info("%s: building artifact %s", stage, final)
    try:
        _write_hydra_record(staging_dir, cfg)
        build(staging)
        finished = time.time()
        check_code_unchanged(stage, package_root)
        pkg_logger.removeHandler(file_handler)
        file_handler.close()
        files = {}
        for p in sorted(staging_dir.rglob("*")):
            if p.is_file():
                rel = p.relative_to(staging_dir).as_posix()
                files[rel] = {"sha256": sha256_file(p), "bytes": p.stat().st_size}
        skipped_reasons: dict[str, int] = {}
        for s in staging.skipped:
            skipped_reasons[s["reason"]] = skipped_reasons.get(s["reason"], 0) + 1
        manifest = {
            "stage": stage,
            "key": key,
            "status": "complete",
            **({"purpose": str(purpose)} if purpose else {}),
            "config": effective_config(config),
            "inputs": described,
            "files": files,
            "code": {"digest": code_digest(stage, package_root),
                     "modules": [p.relative_to(package_root).as_posix()
                                 for p in module_closure(f"affordlearn.stages.{stage}", package_root)]},
            "versions": _library_versions(),
            # What the bytes depend on across machines (SIMD kernels, BLAS build, versions).
            "machine": machine_fingerprint(),
            "timings": {
                "started_unix": started,
                "finished_unix": finished,
                "seconds": round(finished - started, 3),
            },
            "counts": staging.counts,
            "skipped": {"count": len(staging.skipped), "items": staging.skipped, "by_reason": skipped_reasons},
            "notes": staging.notes,
        }
        write_json_atomic(staging_dir / MANIFEST, manifest)
        if final.exists():
            # force=true: move the old artifact aside first so the swap is a pair of renames.
            trash = stage_root / f"{STAGING_PREFIX}old-{key}-{os.getpid()}"
            os.replace(final, trash)
            os.replace(staging_dir, final)
            shutil.rmtree(trash, ignore_errors=True)
        else:
            os.replace(staging_dir, final)
    except BaseException:
        pkg_logger.removeHandler(file_handler)
        file_handler.close()
        shutil.rmtree(staging_dir, ignore_errors=True)
        raise
    log.info("%s: wrote %s in %.1f s (%d skipped)", stage, final, finished - started, len(staging.skipped))
    art = Artifact(stage, key, final, manifest)
    if not purpose:
        mark_used(art)
    return art
