"""Martin's evolved obstacle detector: data, perception, GP, evaluation, driving.

Where things live (see docs/architecture.md): scene making and rendering
(``scenes``, ``render``, ``layout``, ``furnish``, ``textures``, ...), perception
(``operators``, ``windows``, ``primitives``, ``interpreter``, ``baselines``),
data (``labels``, ``dataset``, ``metrics``, ``evaluate``, ``cv``), the run
(``config``, ``problem``, ``experiment``, ``figures``, ``report``), and the
closed loop (``navigate``, ``drive/``, ``live``, ``label/``).
"""

from __future__ import annotations

from evorob.vision.config import DataConfig, GPSettings, VisionConfig
from evorob.vision.dataset import Dataset, FitnessCases, load_dataset
from evorob.vision.evaluate import Estimator, evaluate, evaluate_many, load_estimator
from evorob.vision.experiment import VisionExperiment
from evorob.vision.labels import LabelTable, read_labels
from evorob.vision.problem import VisionProblem

__all__ = [
    "DataConfig",
    "Dataset",
    "Estimator",
    "FitnessCases",
    "GPSettings",
    "LabelTable",
    "VisionConfig",
    "VisionExperiment",
    "VisionProblem",
    "evaluate",
    "evaluate_many",
    "load_dataset",
    "load_estimator",
    "read_labels",
]
