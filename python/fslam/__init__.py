"""fslam: learned monocular dense SLAM (C++/LibTorch) from Python (docs/python.md).

Tensors cross as torch.Tensor without copies; numpy arrays are accepted wherever a tensor is. Errors of the library
are raised as fslam.Error (a RuntimeError) with its message.
"""

# The extension links against torch's own libraries (libtorch_python): torch must be loaded first.
import torch  # noqa: F401

from ._fslam import (  # noqa: F401
    AteResult,
    Error,
    HybridFlowNet,
    Keyframe,
    PriorBranch,
    Sequence,
    Slam,
    SlamResult,
    Trajectory,
    __version__,
    evaluate_traj,
    read_ply,
    read_sequence,
    read_trajectory,
    set_log_level,
    write_ply,
    write_trajectory,
)

__all__ = [
    "AteResult",
    "Error",
    "HybridFlowNet",
    "Keyframe",
    "PriorBranch",
    "Sequence",
    "Slam",
    "SlamResult",
    "Trajectory",
    "evaluate_traj",
    "read_ply",
    "read_sequence",
    "read_trajectory",
    "set_log_level",
    "write_ply",
    "write_trajectory",
]
