# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Camera images -> part fields: a real OpenPose-style 2D network inside the pipeline.

- tfjs_graph / onnx_export: read a TensorFlow.js graph model and rebuild it as ONNX.
- model_store: the default network (tf-pose-estimation mobilenet_thin, Apache-2.0, from the
  npm registry, pinned and checksummed), fetched and converted by scripts/setup.sh.
- layout: network specs (input format, stride, COCO-18 parts and limbs) and the mapping onto
  the 14-joint model (head = max over nose, eyes and ears).
- images: sensor_msgs/Image decoding (rgb8, bgr8, rgba8, bgra8, mono8, mono16, yuv422).
- part_network: the onnxruntime runner (all cameras of a frame in one call).
- movenet, movenet_store, movenet_network, coco17_fields: the second, faster front end,
  MoveNet MultiPose Lightning (Apache-2.0, npm, pinned), converted up to its heads, its
  post-processing in numpy, its grouped COCO-17 keypoints rendered into part fields.
"""
