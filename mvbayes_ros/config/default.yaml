# Default parameters of the tracker node (every parameter, with its default value). Keyed
# '/**' so that the file applies whatever the node is named (-r __node:=) or namespaced.
# Display parameters (confidence_threshold, marker_*, diagnostics_period,
# warning_throttle_period) can be changed while the node runs; the others are read-only.
#   tracker --ros-args --params-file config/default.yaml -p cameras:="['left', 'right']" \
#       -p calibration_file:=/path/to/calibration.json
# Camera inputs are <namespace>/part_fields (mvbayes_msgs/PartFields) and
# <namespace>/camera_info (sensor_msgs/CameraInfo), resolved in the node's namespace (/cam0/...
# at the root, /robot1/cam0/... with -r __ns:=/robot1); the namespace of a camera is its
# calibration name made a valid ROS name (mvbayes_ros.ros.conversions.camera_namespace:
# "0" -> "cam0", "Camera 1" -> "Camera_1") unless camera_namespaces gives one per camera.
# A relative calibration_file is looked up in the working directory, then in the package's
# share directory.
/**:
  ros__parameters:
    # cameras: required, e.g. ['0', '1', '2'] (names as in the calibration file)
    # calibration_file: required
    # camera_namespaces: ['cam0', 'cam1', 'cam2']
    # calibration_image_size: [width, height]  (only for the VoxelPose calibration layout)
    input_mode: part_fields
    world_frame: world
    sync_slop: 0.01
    sync_queue_depth: 10
    sync_max_delay: 0.1
    sync_camera_timeout: 1.0
    sync_jump_threshold: 1.0
    sync_assume_ordered: true
    clock_offset_tolerance: 0.1
    qos_reliability: best_effort
    qos_depth: 5
    confidence_threshold: 0.1
    part_network_model_path: ''
    part_network: openpose
    part_network_input_width: 0
    publish_markers: true
    marker_lifetime: 1.0
    marker_labels: true
    diagnostics_period: 1.0
    warning_throttle_period: 5.0
    stage_timing_file: ''
    # TF (docs/frames.md): camera optical frames in world_frame on /tf_static.
    publish_tf: true
    # camera_frames: ['cam0_optical_frame', ...]  (unset: <camera namespace>_optical_frame)
    world_parent_frame: ''
    world_pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]
    motion_model: gru
    motion_model_path: ''
    gaussian_motion_std: 0.02
    motion_dropout: -1.0
    pose_generator: learned
    pose_generator_path: ''
    generator_dropout: -1.0
    subtractor: analytic
    subtraction_model_path: ''
    device: cpu
    num_threads: 1
    seed: 0
    tracker:
      num_samples: 300
      paf_samples: 10
      eps: 0.1
      resampling: true
      coverage_pairs: true
      coverage_margin_px: 10.0
      coverage_min_fraction: 0.5
      refinement: true
      refine_samples: 50
      joint_std: 0.03
      joint_std_wide: 0.1
      refine_wide_fraction: 0.2
      refine_samples_settled: 0
      num_samples_settled: 0
      settled_max_step: 0.0
      seen_confidence: 0.3
      refine_prior_std: 0.2
      exclusion_radius: 0.25
      exclusion_tolerance: 0.03
      exclusion_reach: 0.5
      limb_length_tolerance: 0.02
      own_limb_margin: 0.03
      own_limb_frames: 3
      own_limb_outlier: 0.1
      proposal_fraction: 0.2
      proposal_radius: 0.5
      proposal_min_pairs: 2
      ray_proposal_radius: 0.3
      limb_proposal_fraction: 0.0
      limb_proposal_paf: 0.3
      limb_proposal_margin: 0.15
      limb_proposal_unseen_only: false
      claim_radius: 0.1
      floor_depth_gain: 0.3
      one_view_forecast_depth: 1.0
      one_view_forecast_scope: track
      floor_frames: 5
      min_ray_descent: 0.15
      max_floor_shift: 0.3
      tracking: true
      peak_threshold: 0.3
      epipolar_threshold_px: 15.0
      reprojection_threshold_px: 15.0
      cluster_distance: 0.05
      cluster_linkage: ward
      multiview_joints: false
      exclusive_peaks: false
      limbs_by_all_views: false
      join_fragments: false
      fragment_join_distance: 0.2
      paf_threshold: 0.5
      min_joints: 5
      pose_distance_threshold: 0.3
      reseed_margin: 1.0
      reacquire_ray_distance: 0.08
      max_reacquire_distance: 1.5
      trigger_threshold: 2.0
      kill_threshold: 0.5
      frames_kept: 10
      frames_kept_one_view: 20
      confirm_frames: 2
      one_view_confirmed_frames: 10
      merge_distance: 0.15
      max_new_tracks: 10
      # world_bounds: [xmin, ymin, zmin, xmax, ymax, zmax]  (unset: none)
      estimate_weights: joint
      track_velocity: 0.2
      max_body_step: 0.2
      subtraction_radius_px: 12.0
      # Bounded work per frame whatever the input (issue 19); 0: no cap.
      max_peaks_per_map: 32
      max_points_per_joint: 512
      max_clusters_per_joint: 64
      max_tracks: 50
      # Cameras whose maps no person makes (flat, noise-like, saturated) are ignored per frame.
      field_checks: true
      field_max_active_fraction: 0.2
      field_max_peaks_per_map: 24.0
