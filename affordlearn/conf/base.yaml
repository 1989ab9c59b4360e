# @package _global_
# Settings every stage shares. Included by each stage's top config.
outputs_root: outputs      # artifacts: <outputs_root>/<stage>/<key>/
seed: 0                    # every random choice derives from it
force: false               # rerun even when a complete artifact exists
n_jobs: 2                  # worker processes (runtime only: not part of artifact keys)
on_error: skip             # skip | fail: what a bad item (capture, affordance) does
# explicit input artifact keys, e.g. inputs.train=3f2a9c1b0d4e (null: by lineage, docs/ARCHITECTURE.md "Default inputs")
inputs: {synth: null, ingest: null, segment: null, features: null, train: null, evaluate: null, predict: null,
         select: null, associate: null, project: null, feature_models: null, seeds: null, transfer: null}

hydra:
  output_subdir: null      # the .hydra/ record is written into the artifact instead
  run:
    dir: .
  sweep:
    dir: ${outputs_root}/.multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
  help:
    app_name: affordlearn ${hydra:job.config_name}
  callbacks:
    jobs:                  # sweeps (-m): where each job logs, one summary line per job at the end
      _target_: affordlearn.launch.JobReport
