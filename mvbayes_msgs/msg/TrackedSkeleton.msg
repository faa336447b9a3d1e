# One tracked person at one time step, as estimated by the multi-camera tracker.
#
# All per-joint arrays have the same length and order as the enclosing
# TrackedSkeletonArray's joint_names.

# Track lifecycle states (field "state").
# Tentative: newly initialised, not yet confirmed by enough consecutive observations.
uint8 TENTATIVE=0
# Confirmed: an established track that is currently observed, or that one camera alone
# still follows (for a few frames, tracker.one_view_confirmed_frames); its per-joint std
# then carries the depth uncertainty.
uint8 CONFIRMED=1
# Lost: kept alive but unobserved in the latest frame(s); pose is a prediction.
uint8 LOST=2

# Identity of the track; stable for the whole life of the track and never reused
# while the tracker runs. Use it to associate skeletons across messages.
uint32 track_id

# Lifecycle state, one of TENTATIVE, CONFIRMED, LOST above.
uint8 state

# Number of frames since the track was started (0 in its first frame).
uint32 age

# Number of consecutive most recent frames in which the track was not observed
# (0 when it was observed in this frame).
uint32 frames_unobserved

# Track score as log10 of the track's likelihood-based score (higher is better);
# comparable between tracks of the same tracker configuration only.
float32 score

# 3D joint positions in the header's world frame, metres (the weighted mean of the
# posterior samples). Entries whose joint_valid is false are unspecified (may be NaN).
geometry_msgs/Point[] joints

# Per-joint positional uncertainty, metres: the weighted root-mean-square distance of
# the posterior samples of that joint from its mean (square root of the trace of the
# joint's position_covariance).
float32[] position_std

# Per-joint confidence in [0, 1] that the joint is observed in the cameras
# (from the part-field responses at the joint's projections).
float32[] joint_confidence

# Per-joint validity: false when the joint could not be estimated; consumers
# should ignore joints, position_std and joint_confidence of invalid joints.
bool[] joint_valid

# ---- Since message version 2 (TrackedSkeletonArray.VERSION) ----

# Root of the body: the hip centre (midpoint of left_hip and right_hip) in the header's
# world frame, metres; the origin of the motion model's normalised pose frame.
geometry_msgs/Point root_position

# Facing direction of the body: yaw in radians about the world z axis, counter-clockwise
# from +x, in (-pi, pi]. It is the left-to-right hip vector plus the left-to-right
# shoulder vector (on the floor plane) turned by +90 degrees; with the hips alone this is
# the motion model's normalisation angle + pi/2. NaN when neither pair is known.
float32 heading

# Velocity of the body in the world frame, m/s: the mean displacement of the torso
# joints (hips, shoulders, neck) that two views saw in both of the last two frames,
# divided by the time between those frames' stamps. It holds while no torso joint is
# seen twice (one view or none sees the person). NaN in all three components while
# unknown (the first frames of a track, or the first frame the tracker processes).
geometry_msgs/Vector3 velocity

# Per-joint 3x3 position covariance in the world frame, m^2, row-major: 9 values per
# joint in joint_names order, 9 * J in all; element (r, c) of joint j is at
# 9 * j + 3 * r + c. It is the weighted covariance of the posterior samples; a joint only
# one camera sees has its large eigenvalue along that camera's line of sight.
float32[] position_covariance

# Track confidence in [0, 1]: (score - kill_threshold) / (trigger_threshold -
# kill_threshold), clipped, with the tracker's tracker.kill_threshold and
# tracker.trigger_threshold: 0 when the part fields of the views support the track no
# more than at the score below which it counts as unobserved (and ends after
# frames_kept frames), 1 when they support it as strongly as a new track needs to start.
float32 confidence
