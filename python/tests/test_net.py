"""fslam.PriorBranch and fslam.HybridFlowNet forward passes against the CLI on the same weights and input, and the
network flow source of fslam.Slam against `fslam slam --flow-source network`."""

import numpy as np
import pytest
import torch

import fslam
from conftest import SLAM_CONFIG, SLAM_OVERRIDES
from test_slam import assert_same_outputs, run_module

PRIOR_FORMAT = "fslam.prior.foundationstereo-vits.v1"
# The network on the CPU is slow at DROID-SLAM's iteration counts: 12 frames and fewer updates (3.5 s a run).
NETWORK_OVERRIDES = SLAM_OVERRIDES + [
    "input.max_frames=12",
    "slam.warmup=4",
    "frontend.init_iterations=2",
    "frontend.iterations=1",
    "frontend.extra_iterations=1",
    "backend.passes=[2]",
    "filler.iterations=2",
]


@pytest.fixture(scope="module")
def prior_weights(tmp_path_factory):
    """The untrained branch's weights in the converter's format (aliases, which share storage, written once)."""
    torch.manual_seed(3)
    weights, seen = {}, set()
    for name, tensor in fslam.PriorBranch().state_dict().items():
        if tensor.data_ptr() not in seen:
            seen.add(tensor.data_ptr())
            weights[name] = tensor.clone()
    path = tmp_path_factory.mktemp("prior") / "prior.pt"
    torch.save({**weights, "__format__": PRIOR_FORMAT}, path)
    return path


def test_prior_branch_equals_prior_features(tmp_path, fslam_cli, prior_weights):
    generator = torch.Generator().manual_seed(4)
    image = torch.randint(0, 256, (3, 128, 128), dtype=torch.uint8, generator=generator)
    outputs = fslam.PriorBranch(prior_weights)(image)
    assert set(outputs) == {"features", "hidden", "context"}
    assert outputs["features"].shape == (1, 128, 16, 16) and not outputs["features"].requires_grad
    # `fslam prior-features` runs the branch's raw heads on the half-resolution image forward() pools to.
    half = torch.nn.functional.avg_pool2d(image[None].float(), 2)[0]
    np.save(tmp_path / "half.npy", half.permute(1, 2, 0).numpy())
    fslam_cli("prior-features", "--weights", prior_weights, "--image", tmp_path / "half.npy", "--output", tmp_path)
    cli = {
        name: torch.from_numpy(np.load(tmp_path / f"{name}.npy"))[None]
        for name in ("feature_x4", "cnet_hidden04", "cnet_context04")
    }
    # Same library code and weights; float32 pooling in torch vs in the branch: rounding only.
    torch.testing.assert_close(outputs["features"], cli["feature_x4"], rtol=1e-4, atol=1e-5)
    torch.testing.assert_close(outputs["hidden"], torch.tanh(cli["cnet_hidden04"]), rtol=1e-4, atol=1e-5)
    torch.testing.assert_close(outputs["context"], torch.relu(cli["cnet_context04"]), rtol=1e-4, atol=1e-5)


def test_prior_branch_state_dict_is_shared(prior_weights):
    branch = fslam.PriorBranch(prior_weights)
    first = next(iter(branch.state_dict().values()))
    assert first.data_ptr() == next(iter(branch.state_dict().values())).data_ptr()


def test_hybrid_flow_net_encode(checkpoint):
    ckpt, exported = checkpoint
    from_checkpoint, from_export = fslam.HybridFlowNet.load(ckpt), fslam.HybridFlowNet.load(exported)
    assert from_checkpoint.prior == "none" and from_checkpoint.parameter_count > 0 and from_checkpoint.step == 3
    images = torch.randint(0, 256, (2, 3, 64, 96), dtype=torch.uint8, generator=torch.Generator().manual_seed(5))
    a, b = from_checkpoint.encode(images), from_export.encode(images.numpy())
    for name in ("descriptor", "hidden", "input"):
        assert a[name].shape == (1, 2, 128, 8, 12), name
        torch.testing.assert_close(a[name], b[name], rtol=0, atol=0)  # the export keeps float32 weights exactly
    # Frames are encoded independently: a batch of two is the two alone.
    torch.testing.assert_close(from_checkpoint.encode(images[1:])["descriptor"][0, 0], a["descriptor"][0, 1])


def test_network_slam_equals_cli(tmp_path, fslam_cli, checkpoint, synth_sequence):
    _, exported = checkpoint  # barely trained: the run is meaningless, but the same in both
    fslam_cli(
        "slam",
        "--config",
        SLAM_CONFIG,
        "--dataset",
        "tartanair",
        "--input",
        synth_sequence,
        "--flow-source",
        "network",
        "--weights",
        exported,
        "--output",
        tmp_path / "cli",
        *NETWORK_OVERRIDES,
    )
    slam, _ = run_module(synth_sequence, flow_source="network", weights=exported, overrides=NETWORK_OVERRIDES)
    slam.save(tmp_path / "module")
    assert_same_outputs(tmp_path / "cli", tmp_path / "module")
