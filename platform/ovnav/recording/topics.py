"""Topic names, frame ids and message encodings of a run recording (what Foxglove shows).

Protobuf (Foxglove schemas): ``/camera/rgb`` CompressedImage (jpeg), ``/camera/goal_mask`` RawImage
mono8 (0/255), ``/camera/depth`` RawImage 32FC1 (m), ``/lidar/points`` PointCloud (float32 x, y, z,
intensity), ``/tf`` FrameTransform odom -> base_link, ``/odom/pose`` PoseInFrame.
JSON: ``/step`` (goal, discrete action, observation summary), ``/cmd_vel`` (twist requested and
sent), ``/hazards``, ``/policy`` (action probabilities, value, goal), ``/run`` (run metadata).
"""

RGB = "/camera/rgb"
GOAL_MASK = "/camera/goal_mask"
DEPTH = "/camera/depth"
LIDAR = "/lidar/points"
TF = "/tf"
POSE = "/odom/pose"
STEP = "/step"
CMD_VEL = "/cmd_vel"
HAZARDS = "/hazards"
POLICY = "/policy"
RUN = "/run"

ODOM_FRAME = "odom"
BASE_FRAME = "base_link"
CAMERA_FRAME = "camera"
