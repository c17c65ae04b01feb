# The vision state of the authors' update_som node (mpc_vision; docs/method.md §2.5): the mesh in
# world frame (iri_wam_link_base), canonical order, as [x..; y..; z..; vx..; vy..; vz..] of
# size x size nodes [m, m/s]; header.stamp is the capture time of the mesh it came from.
# Assumed definition (the layout the data pack describes: header, size, float32 states[6 n^2]).
Header header
int32 size
float32[] states
