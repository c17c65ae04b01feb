# clothmpc_wam_sim_node --mode lockstep: published after each step's TCP pose and joint states
# (latched, so a late subscriber has the current one). A lockstep client's sensor/ros_mesh
# waits, before it reports the meshes of a step, until it has this message for the step and
# the mesh captured at last_mesh_capture: the meshes, the TCP and this message travel on
# separate connections, and nothing orders them across connections (one connection is in
# order, so the last mesh in means every earlier one is in).
Header header              # stamp: the step's end on sim time
uint32 step                # steps taken so far
uint32 meshes_published    # meshes published on the mesh topic so far
time last_mesh_capture     # capture stamp of the last of them (zero when none)
