# All people tracked at one time step by the multi-camera tracker.

# Version of this message and of TrackedSkeleton. Version 2 added root_position,
# heading, velocity, position_covariance and confidence to TrackedSkeleton, and
# limb_names and ended_track_ids here. Bags recorded with version 1 still replay: they
# carry their own message definition (see the README's bag tools).
uint8 VERSION=2

# frame_id: the world frame the joints are expressed in (parameter world_frame,
# "world" by default; z up, metres, REP-103).
# stamp: the header stamp of the synchronised camera frames this estimate came
# from (not the time of publication), so it can be matched to the images.
std_msgs/Header header

# Names of the joints, in the order of every per-joint array of every skeleton
# (e.g. left_hip, left_knee, ..., neck, nose for the 14-joint model).
string[] joint_names

# The tracks, one per person (tentative, confirmed and lost tracks; filter by
# TrackedSkeleton.state). Empty when nobody is tracked.
TrackedSkeleton[] skeletons

# ---- Since message version 2 ----

# The limbs of the body model (the skeleton's bones, as drawn and as the part affinity
# fields of PartFields), each "<from joint>-<to joint>" with names from joint_names.
string[] limb_names

# IDs of the tracks that ended in this step (left, lost for too long, or merged into an
# older duplicate); none of them appears again. Downstream nodes can drop their state.
uint32[] ended_track_ids
