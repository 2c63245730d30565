# Scenes that look like ../shared/data/robocup_ml's frames (Middle Size League robots, 608x800
# portrait fisheye). The lens was estimated from the dataset's ball labels with
#   python3 scripts/estimate-camera-profile.py ../shared/data/robocup_ml.imagetagger.txt --size 608x800
# (fov 67, k1 -0.285, k2 0.040 on all 297 usable balls; 61-67, -0.26 to -0.30 per recording year).
# Camera height and tilt are read off the frames (the horizon sits near the middle); the ball is a
# size-5 football, the goal the league's 2 m x 1 m.
type: mesh
camera:
  width: 608
  height: 800
  horizontal_fov_deg: 67
  k1: -0.285
  k2: 0.04
  height_m: [0.6, 0.8]
  tilt_deg: [0, 15]
  look_at_goal: 0.5
ball:
  diameter: 0.22
  count: [1, 2]
  distance: [0.5, 10]
robots:
  height: 0.8
  count: [1, 5]
goal:
  width: 2.0
  height: 1.0
  post_diameter: 0.125
field:
  length: 18
  width: 12
  border: 1
  line_width: 0.125
sun:
  elevation_deg: [40, 90]
