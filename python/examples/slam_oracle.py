"""Online SLAM from Python on a `fslam synth` sequence with the ground-truth oracle, then its ATE.

    python python/examples/slam_oracle.py SEQUENCE_DIR OUTPUT_DIR

(docs/python.md; the test suite runs it.)
"""

import sys

import fslam

sequence_dir, output_dir = sys.argv[1], sys.argv[2]
overrides = ["input.height=96", "input.width=128", "slam.motion_thresh=0.6", "runtime.threads=1"]
frames = fslam.read_sequence(sequence_dir, config="configs/slam/demo.yaml", overrides=overrides, load_depth=True)
slam = fslam.Slam(config="configs/slam/demo.yaml", flow_source="oracle", overrides=overrides)
for frame in frames:  # dict(image, timestamp, intrinsics, depth, pose): the arguments of track()
    slam.track(**frame)
result = slam.finish()
result.save(output_dir)  # trajectory.txt, keyframes.txt, depth/, cloud.ply, stats.json, config.yaml

truth = fslam.read_trajectory(f"{sequence_dir}/pose_left.txt")  # TartanAir poses, paired by index
ate = fslam.evaluate_traj(truth, fslam.Trajectory([], result.trajectory.poses), align="sim3")
points, colours = result.point_cloud
print(f"{len(result)} frames, {len(result.keyframes)} keyframes, {len(points)} points, ATE {ate.rmse:.6f} m")
