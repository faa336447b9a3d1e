# Tracker parameters for lock-step bag replay (replay --step-topic, launch/replay.launch.py):
# the cameras pause while the tracker works, which is not a dead camera, and a frame is complete
# once all its part-field messages are through, which may take longer than the live wait.
/**:
  ros__parameters:
    qos_reliability: reliable
    sync_camera_timeout: 15.0
    sync_max_delay: 2.0
