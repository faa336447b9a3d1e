# All people tracked at one time step by the multi-camera tracker.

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
