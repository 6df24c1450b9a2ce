# One point of a tool path: where the tool point T should be, how fast it should move
# there, and when. Positions are in the goal's frame (FollowToolPath: header.frame_id).

# Position of the tool point [m].
geometry_msgs/Point position

# Velocity of the tool point [m/s]. All three components NaN: the node interpolates the
# velocity from the neighbouring points.
geometry_msgs/Vector3 velocity

# Time of this point after the start of the path [s]; increasing along the path.
builtin_interfaces/Duration time_from_start
