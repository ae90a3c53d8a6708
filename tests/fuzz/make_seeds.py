"""Writes the binary seeds of the fuzz corpus: python tests/fuzz/make_seeds.py [CORPUS_DIR] (the venv's Python).

.npy arrays by NumPy itself, PLY clouds as fslam writes them (base::write_ply), a prior weight file as
tools/convert_foundationstereo.py writes it (torch.save of a dict), and torch archives laid out as a `model.fslam`
and a training checkpoint (TorchScript modules whose attributes are the archive's entries, which is what
torch::serialize::OutputArchive writes) with a handful of small weights instead of a whole network, so that every
seed stays a few KB. The text seeds are heads of real files (docs/fuzzing.md).
"""

import os
import struct
import sys
from typing import Dict

import numpy as np
import torch

CORPUS = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "corpus")
PRIOR_FORMAT = "fslam.prior.foundationstereo-vits.v1"  # net/prior/prior_weights.h kPriorWeightFormat


def target_dir(name):
    path = os.path.join(CORPUS, name)
    os.makedirs(path, exist_ok=True)
    return path


def write_npy_seeds():
    d = target_dir("npy")
    np.save(os.path.join(d, "f4_2x3.npy"), np.arange(6, dtype="<f4").reshape(2, 3))
    np.save(os.path.join(d, "u2_be_fortran.npy"), np.asfortranarray(np.arange(12, dtype=">u2").reshape(3, 4)))
    np.lib.format.write_array(open(os.path.join(d, "f8_v2.npy"), "wb"), np.linspace(0, 1, 5), version=(2, 0))
    np.save(os.path.join(d, "b1_scalar.npy"), np.array(True))
    np.save(os.path.join(d, "i8_empty.npy"), np.zeros((0, 3), dtype="<i8"))


def write_ply_seeds():
    d = target_dir("ply")
    points = [(0.0, 0.0, 0.0), (1.0, 2.0, 3.0), (-1.5, 0.25, 4.0)]
    header = "ply\nformat {}\nelement vertex 3\nproperty {} x\nproperty {} y\nproperty {} z\nend_header\n"
    with open(os.path.join(d, "binary_le.ply"), "wb") as f:
        f.write(header.format("binary_little_endian 1.0", "float", "float", "float").encode())
        for p in points:
            f.write(struct.pack("<3f", *p))
    with open(os.path.join(d, "ascii.ply"), "w") as f:
        f.write(header.format("ascii 1.0", "double", "double", "double"))
        for p in points:
            f.write("{} {} {}\n".format(*p))
    with open(os.path.join(d, "big_endian_colours_faces.ply"), "wb") as f:
        f.write(
            b"ply\nformat binary_big_endian 1.0\ncomment colours\nelement vertex 2\nproperty double x\n"
            b"property double y\nproperty double z\nproperty uchar red\nproperty uchar green\n"
            b"property uchar blue\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
        )
        for p in points[:2]:
            f.write(struct.pack(">3d3B", *p, 200, 100, 50))
        f.write(struct.pack(">B3i", 3, 0, 1, 1))


class Exported(torch.nn.Module):
    """The entries of an exported model.fslam (io/model_file.cpp), two small weights, a digest that does not match."""

    format: str
    format_version: int
    config: str
    weights: Dict[str, torch.Tensor]
    weights_digest: int
    step: int
    source_checkpoint: str
    project_version: str
    created_utc: str
    storage_dtype: str

    def __init__(self):
        super().__init__()
        self.format = "fslam.model"
        self.format_version = 1
        self.config = "model:\n  prior: none\n  corr_levels: 4\n"
        self.weights = {"update.gru.weight": torch.ones(2, 3), "update.gru.bias": torch.zeros(2).half()}
        self.weights_digest = 12345
        self.step = 10
        self.source_checkpoint = "checkpoints/step_10.pt"
        self.project_version = "0.1.0"
        self.created_utc = "2026-12-21T12:00:00Z"
        self.storage_dtype = "float16"


class Child(torch.nn.Module):
    def __init__(self):
        super().__init__()
        self.weight = torch.nn.Parameter(torch.ones(2, 2))


class Model(torch.nn.Module):
    def __init__(self):
        super().__init__()
        self.register_buffer("scale", torch.ones(1))
        self.update = Child()


class Checkpoint(torch.nn.Module):
    """A training checkpoint (train/trainer.cpp save_checkpoint): the model as a nested module."""

    format_version: int
    step: int
    config: str
    prior: str

    def __init__(self):
        super().__init__()
        self.format_version = 1
        self.step = 3
        self.config = "model:\n  prior: none\n  corr_radius: 3\n"
        self.prior = "none"
        self.model = Model()


def write_model_seeds():
    d = target_dir("model_file")
    torch.jit.save(torch.jit.script(Exported()), os.path.join(d, "exported.fslam"))
    torch.jit.save(torch.jit.script(Checkpoint()), os.path.join(d, "checkpoint.pt"))


def write_prior_seeds():
    d = target_dir("prior_weights")
    torch.save(
        {"__format__": PRIOR_FORMAT, "feature.stem.weight": torch.ones(2, 3), "cnet.norm3.bias": torch.zeros(2)},
        os.path.join(d, "prior.pt"),
    )
    torch.save(
        {"__format__": PRIOR_FORMAT, "feature.view": torch.arange(12.0).view(3, 4)[:, 1:]},
        os.path.join(d, "strided_view.pt"),
    )


write_npy_seeds()
write_ply_seeds()
write_model_seeds()
write_prior_seeds()
