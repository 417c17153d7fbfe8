# The demonstration camera: 640 x 480, a 50 degree vertical field of view, no distortion,
# 1 m in front of the front table's middle and 0.5 m above it, looking down at it. The
# orientation is the camera frame (x right, y down, z along the view) in the world.
width: 640
height: 480
fx: 514.6816609222941
fy: 514.6816609222941
cx: 320.0
cy: 240.0
distortion:
- 0.0
- 0.0
- 0.0
- 0.0
- 0.0
position:
- 0.0
- -0.85
- 1.25
orientation:
- -0.8403443694114685
- 0.0
- 0.0
- 0.5420528650283813
