"""Learning the tool orientation from demonstration videos (thesis ch. 5, §6.2.2).

The data flow::

    demonstration.record_demonstration  -> videos from demo_cam, with the truth per frame
    pose_dataset.generate_pose_dataset  -> rendered tool images with exact 6-D labels
    pose_training.train_network         -> locator, pose and refinement networks (pose_net; safetensors)
    pose_estimate.PoseEstimator         -> T_cam_tool per frame (keypoints, point-and-line PnP)
    depth_fit.refine_with_depth         -> with the aligned depth image: the pose refined along the line of sight
    metrics.add_s                       -> ADD-S against the truth
    orientation.learn_orientation       -> T' per frame (tip on the root), geodesic median over the videos
"""

from deburr_env._lazy import lazy_exports

__all__ = [
    "Demonstration",
    "DemonstrationConfig",
    "ExpertMotionConfig",
    "LearnedOrientation",
    "PoseDatasetConfig",
    "PoseEstimator",
    "add",
    "add_s",
    "chordal_mean",
    "generate_pose_dataset",
    "geodesic_median",
    "learn_orientation",
    "load_learned_orientation",
    "record_demonstration",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "Demonstration": "demonstration",
    "DemonstrationConfig": "demonstration",
    "ExpertMotionConfig": "expert_motion",
    "LearnedOrientation": "orientation",
    "PoseDatasetConfig": "pose_dataset",
    "PoseEstimator": "pose_estimate",
    "add": "metrics",
    "add_s": "metrics",
    "chordal_mean": "rotation_average",
    "generate_pose_dataset": "pose_dataset",
    "geodesic_median": "rotation_average",
    "learn_orientation": "orientation",
    "load_learned_orientation": "orientation",
    "record_demonstration": "demonstration",
})
