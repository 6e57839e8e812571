"""Learning from demonstration: SMMD-DTW alignment and GMM/GMR reference.

Pure numerics (numpy, scipy, scikit-learn, numba): no MuJoCo, no files, no
network. Typical use::

    from learning import LearnConfig, learn
    model = learn(demos, config=LearnConfig(clusters=10, components=12))
    pred = model.predict(t)          # means and 3x3 covariances at times t [s]

Task-parameterised (taught at several jack poses, executed at a new one)::

    from learning import Frame
    frames = [{"start": Frame.planar(...), "jack": Frame.planar(...)} for each demo]
    model = learn(demos, frames=frames)
    pred = model.predict(t, frames={"start": ..., "jack": Frame.planar(x, y, yaw)})
    moved = model.at({"start": ..., "jack": ...})   # reference arrays at that situation

Units are SI throughout: time [s], position [m], force [N].
"""

from learning.align import Alignment, align, pair_distance, pair_path, warp_to_reference
from learning.config import LearnConfig
from learning.data import ChannelScaler, Trajectory, as_trajectories
from learning.dtw import DTWResult, band_limits, dtw_distance, dtw_path
from learning.errors import (
    InvalidConfig,
    InvalidDemonstration,
    InvalidFrame,
    InvalidModel,
    LearningError,
    NotEnoughDemonstrations,
    NotEnoughSamples,
)
from learning.frames import Frame, Situation
from learning.gmr import GaussianMixture, condition, fit_gmm
from learning.model import FORMAT, LearnedModel, Prediction
from learning.pipeline import learn
from learning.quality import outlier_flags, quality_report, rms_jerk
from learning.segment import Segmentation, segment_phases
from learning.tp import TaskGMM, fit_tp_gmm, gaussian_product
from learning.tp_model import TaskParameters

__all__ = [
    "FORMAT",
    "Alignment",
    "ChannelScaler",
    "DTWResult",
    "Frame",
    "GaussianMixture",
    "InvalidConfig",
    "InvalidDemonstration",
    "InvalidFrame",
    "InvalidModel",
    "LearnConfig",
    "LearnedModel",
    "LearningError",
    "NotEnoughDemonstrations",
    "NotEnoughSamples",
    "Prediction",
    "Segmentation",
    "Situation",
    "TaskGMM",
    "TaskParameters",
    "Trajectory",
    "align",
    "as_trajectories",
    "band_limits",
    "condition",
    "dtw_distance",
    "dtw_path",
    "fit_gmm",
    "fit_tp_gmm",
    "gaussian_product",
    "learn",
    "outlier_flags",
    "pair_distance",
    "pair_path",
    "quality_report",
    "rms_jerk",
    "segment_phases",
    "warp_to_reference",
]
