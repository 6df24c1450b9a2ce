# How one FollowToolPath goal ended, as controller_node publishes it on ~/goal_records
# (transient local): the goal, the joint states its periods were judged on, its result.
# Lengths in metres; the indices as in the action's result.

# The goal's UUID, in hex.
string goal_id

# Header stamps [ns] of the joint states of the goal's first and last periods.
int64 first_stamp_ns
int64 last_stamp_ns

# The result the goal's client received (FollowToolPath.Result).
int32 error_code
string error_string
float64 max_error
float64 rms_error
float64 max_constraint_error
float64 w_m
float64 w_c
uint32 fallbacks
