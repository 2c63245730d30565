# A humanoid KidSize robot's view: a 640x480 camera in its head, the league's field and goals, and
# the project's own football (examples/meshes/ball.gltf). Every key is optional (the defaults are
# these); schemas/scene.schema.json documents them.
#   xyolo synth --scene examples/scenes/humanoid.yaml -n 2000 -o synth-humanoid
type: mesh
camera:
  width: 640
  height: 480
  horizontal_fov_deg: 70
  k1: 0
  k2: 0
  height_m: [0.45, 0.95]
  tilt_deg: [5, 50]
  look_at_goal: 0.5
ball:
  mesh: ../meshes/ball.gltf
  diameter: 0.15
  count: [1, 1]
  distance: [0.3, 6]
  in_view: 0.85
robots:
  mesh: ../meshes/robot.gltf
  height: 0.65
  count: [0, 3]
goal:
  width: 2.6
  height: 1.2
  post_diameter: 0.1
field:
  length: 9
  width: 6
  border: 1
  line_width: 0.05
sun:
  elevation_deg: [25, 80]
image:
  motion_blur: 0.3
  motion_blur_px: [3, 14]
  noise: 0.02
  supersampling: 1
