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

# 3D joint positions in the header's world frame, metres (the mean of the
# posterior samples). Entries whose joint_valid is false are unspecified (may be NaN).
geometry_msgs/Point[] joints

# Per-joint positional uncertainty, metres: the standard deviation of the
# posterior samples of that joint (root of the mean per-axis variance).
float32[] position_std

# Per-joint confidence in [0, 1] that the joint is observed in the cameras
# (from the part-field responses at the joint's projections).
float32[] joint_confidence

# Per-joint validity: false when the joint could not be estimated; consumers
# should ignore joints, position_std and joint_confidence of invalid joints.
bool[] joint_valid
