"""Learning the tool orientation from demonstration videos (thesis ch. 5, §6.2.2).

The data flow::

    demonstration.record_demonstration  -> videos from demo_cam, with the truth per frame
    pose_dataset.generate_pose_dataset  -> rendered tool images with exact 6-D labels
    pose_net.train_pose_net             -> keypoint + rotation network (safetensors)
    pose_estimate.PoseEstimator         -> T_cam_tool per frame (keypoints, PnP, refinement)
    metrics.add_s                        -> ADD-S against the truth
    orientation.learn_orientation       -> T' per frame, rotation-averaged over the videos
"""
