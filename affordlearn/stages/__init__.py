"""Pipeline stages, in order. Each module has ``run(cfg) -> Artifact`` and a Hydra ``main``."""

#: stage name -> one-line description, in pipeline order (the CLI lists them like this).
STAGES: dict[str, str] = {
    "synth": "write the default synthetic RGB-D capture dataset (procedural objects, Kinect-v1 noise)",
    "ingest": "index and validate a folder of RGB-D captures with labels.csv and intrinsics.json",
    "segment": "segment the table plane and keep the object's point cloud and image mask",
    "features": "extract the paper's 234-dim named feature vector (+ CNN embedding, per-point codes)",
    "extract": "ingest -> segment -> features on a folder of captures",
    "train": "LMCA-R per affordance over 25 random 70/30 splits with CV over c and lambda",
    "evaluate": "kNN / SVM / CNN-SVM baselines on the same splits; Table 1 and the d ablation",
    "predict": "predict the affordances of new captures with a trained model",
    "transfer": "score a trained model and the baselines on labelled real captures (synthetic to real)",
    "select": "feature-selection barplots: per-group weight and KL to uniform (Fig. 3-4)",
    "associate": "affordance association: KL divergence between affordances (Table 2)",
    "project": "feature projection: per-point importance maps on the objects (Fig. 5)",
    "seeds": "the spread of Table 1's averages over seeds (after make paper-tables-seeds)",
    "report": "one Markdown + HTML report with every table and figure",
}


def stage_rank(stage: str) -> int:
    """Where ``stage`` comes in :data:`STAGES` (an unknown stage last): the order lists and locks sort by."""
    return list(STAGES).index(stage) if stage in STAGES else len(STAGES)
