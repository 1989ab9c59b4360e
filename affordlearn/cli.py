"""``affordlearn <stage> [hydra overrides]``: dispatch to the stage's own Hydra app.

The CLI holds no logic: it only picks the stage module and hands it the rest of argv.
"""

from __future__ import annotations

import importlib
import os
import sys

# One BLAS/OpenMP thread per process unless the user says otherwise: the stages parallelise
# across processes (n_jobs), and a multi-threaded BLAS in the main process changes float
# summation order from run to run, which made the material model differ between two runs.
for _variable in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

from affordlearn import __version__  # noqa: E402 (after the thread defaults)
from affordlearn.errors import AffordlearnError  # noqa: E402
from affordlearn.runs import COMMANDS  # noqa: E402
from affordlearn.stages import STAGES  # noqa: E402


def usage() -> str:
    width = max(len(s) for s in (*STAGES, *COMMANDS))
    lines = [
        f"affordlearn {__version__}: learn object affordances from RGB-D captures (LMCA-R)",
        "",
        "usage: affordlearn <stage> [hydra overrides]   e.g. affordlearn train +affordance=stirring",
        "       affordlearn <stage> --help              every setting of the stage: its default and what it does",
        "",
        "stages (pipeline order):",
    ]
    lines += [f"  {name:<{width}}  {desc}" for name, desc in STAGES.items()]
    lines += ["", "commands (no Hydra, key=value arguments):"]
    lines += [f"  {name:<{width}}  {desc}" for name, (desc, _) in COMMANDS.items()]
    lines += ["", "make paper-tables runs them all on the default synthetic dataset."]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help", "help"):
        print(usage())
        return 0
    if argv[0] == "--version":
        print(__version__)
        return 0
    stage = argv[0]
    if stage in COMMANDS:
        try:
            return COMMANDS[stage][1](argv[1:])
        except AffordlearnError as err:
            print(f"affordlearn {stage}: error: {err}", file=sys.stderr)
            return 2
    if stage not in STAGES:
        print(
            f"affordlearn: error: unknown stage '{stage}'; valid stages: {', '.join(STAGES)}; "
            f"commands: {', '.join(COMMANDS)}",
            file=sys.stderr,
        )
        return 2
    module = importlib.import_module(f"affordlearn.stages.{stage}")
    sys.argv = [f"affordlearn-{stage}", *argv[1:]]
    module.main()
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
