# The goal of IRI's WAM Cartesian controller (iri_wam_controller/CartesianControllerNewGoal):
# the desired TCP pose in world and the time [s] the controller takes to reach it (the authors
# send 0.01 s). Assumed definition (data pack README §4: "the same stamp and pose as u_TCP,
# plus duration = 0.01 s").
geometry_msgs/PoseStamped desired_pose
float64 duration
