# Part fields of one camera image: per-joint confidence maps and per-limb part
# affinity fields (PAFs), as produced by a 2D pose network (OpenPose style).
# This is the tracker's input in "part fields" mode.
#
# Field geometry: cell (row r, column c) holds the value at image pixel
# (u, v) = (c * stride, r * stride); pixel (u, v) maps to field coordinates
# (u / stride, v / stride). For an image of image_width x image_height pixels,
# width = ceil(image_width / stride) and height = ceil(image_height / stride).

# Value encodings (field "encoding").
# Little-endian IEEE float32, 4 bytes per value; conf in [0, 1], PAF components in [-1, 1].
uint8 ENCODING_FLOAT32=0
# One byte q per value: confidence = q / 255, PAF component = (q - 128) / 127.
uint8 ENCODING_UINT8=1

# frame_id: the camera's optical frame (as in its sensor_msgs/CameraInfo).
# stamp: the stamp of the image the fields were computed from.
std_msgs/Header header

# Size in pixels of the source image the fields were computed from.
uint32 image_width
uint32 image_height

# Image pixels per field cell (e.g. 8.0 for a network with output stride 8). Must be > 0.
float32 stride

# Size of each field plane in cells (rows, columns).
uint32 height
uint32 width

# Names of the J joints, in the order of the confidence planes.
string[] joint_names

# Names of the L limbs, in the order of the PAF planes; each is "<from joint>-<to joint>"
# with joint names from joint_names; the PAF points from the first joint to the second.
string[] limb_names

# Encoding of confidence and pafs, one of the ENCODING_* constants above.
uint8 encoding

# Confidence maps: J x height x width values, row-major (joint, row, column),
# encoded as given by encoding.
uint8[] confidence

# Part affinity fields: L x 2 x height x width values, row-major (limb, component,
# row, column); component 0 is the x (image right) and 1 the y (image down)
# component of the limb direction scaled by affinity. Encoded as given by encoding.
uint8[] pafs
