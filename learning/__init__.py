"""Learning from demonstration: SMMD-DTW alignment and GMM/GMR reference.

Pure numerics (numpy, scipy, scikit-learn, numba): no MuJoCo, no files, no
network. Typical use::

    from learning import LearnConfig, learn
    model = learn(demos, config=LearnConfig(clusters=10, components=12))
    pred = model.predict(t)          # means and 3x3 covariances at times t [s]

Units are SI throughout: time [s], position [m], force [N].
"""

from learning.align import Alignment, align, pair_distance, pair_path, warp_to_reference
from learning.config import LearnConfig
from learning.data import ChannelScaler, Trajectory, as_trajectories
from learning.dtw import DTWResult, band_limits, dtw_distance, dtw_path
from learning.errors import (
    InvalidConfig,
    InvalidDemonstration,
    InvalidModel,
    LearningError,
    NotEnoughDemonstrations,
    NotEnoughSamples,
)
from learning.gmr import GaussianMixture, condition, fit_gmm
from learning.model import FORMAT, LearnedModel, Prediction
from learning.pipeline import learn
from learning.quality import outlier_flags, quality_report, rms_jerk
from learning.segment import Segmentation, segment_phases

__all__ = [
    "FORMAT",
    "Alignment",
    "ChannelScaler",
    "DTWResult",
    "GaussianMixture",
    "InvalidConfig",
    "InvalidDemonstration",
    "InvalidModel",
    "LearnConfig",
    "LearnedModel",
    "LearningError",
    "NotEnoughDemonstrations",
    "NotEnoughSamples",
    "Prediction",
    "Segmentation",
    "Trajectory",
    "align",
    "as_trajectories",
    "band_limits",
    "condition",
    "dtw_distance",
    "dtw_path",
    "fit_gmm",
    "learn",
    "outlier_flags",
    "pair_distance",
    "pair_path",
    "quality_report",
    "rms_jerk",
    "segment_phases",
    "warp_to_reference",
]
