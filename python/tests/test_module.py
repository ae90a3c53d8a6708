"""The module itself: its version is the program's, and it runs on the torch it was built against."""

import torch

import fslam


def test_version_is_the_programs(fslam_cli):
    assert fslam_cli("version").splitlines()[0] == f"fslam {fslam.__version__}"


def test_built_against_the_loaded_torch(fslam_cli):
    compiled = next(line for line in fslam_cli("version").splitlines() if line.endswith("(compiled against)"))
    assert compiled.split()[1] == torch.__version__.split("+")[0]
