# The Campus dataset (3 cameras "0".."2", 360 x 288, 25 Hz, VoxelPose calibration layout, which
# has no image size). Topics /cam0/part_fields ... /cam2/part_fields and /camN/camera_info.
#   tracker --ros-args --params-file config/default.yaml --params-file config/campus.yaml
/**:
  ros__parameters:
    cameras: ['0', '1', '2']
    camera_namespaces: ['cam0', 'cam1', 'cam2']
    calibration_file: data/campus/calibration_campus.json
    calibration_image_size: [360, 288]
    world_frame: world
    sync_slop: 0.015
    sync_max_delay: 0.1
    tracker:
      # Images a third of Shelf's size: pixel tolerances scaled down (not tuned on Campus).
      epipolar_threshold_px: 8.0
      reprojection_threshold_px: 8.0
      subtraction_radius_px: 6.0
      # Low-resolution views measure limbs less well: a wider band around each track's own
      # limb lengths (synthetic Campus scenes 0-2: mean MOTA 0.785 -> 0.814, aAvg 93.36 ->
      # 93.97; the studio's 1032x776 views keep the default 0.03).
      own_limb_margin: 0.06
