# The cloth mesh of the segmentation node (M. Arduengo's cloth_segmentation; docs/method.md §2.5):
# size x size nodes in the camera optical frame (x right, y down, z depth) [m], in the node's
# own order (column-major over the image), NaN where a node has no depth; header.stamp is the
# image acquisition time. Assumed definition: the package is not public; see docs/ros.md,
# "Topics and message definitions".
Header header
float32[] x
float32[] y
float32[] z
int32 size
