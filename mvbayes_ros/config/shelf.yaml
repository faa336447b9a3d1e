# The Shelf dataset (5 cameras "0".."4", 1032 x 776, 25 Hz), as converted to a bag by
# convert_dataset: topics /cam0/part_fields ... /cam4/part_fields and /camN/camera_info.
# Use with default.yaml for the remaining parameters:
#   tracker --ros-args --params-file config/default.yaml --params-file config/shelf.yaml
/**:
  ros__parameters:
    cameras: ['0', '1', '2', '3', '4']
    camera_namespaces: ['cam0', 'cam1', 'cam2', 'cam3', 'cam4']
    calibration_file: data/shelf/calibration.json
    world_frame: world
    # 25 Hz: frames are 40 ms apart; the converter stamps all cameras of a frame alike.
    sync_slop: 0.015
    sync_max_delay: 0.1
