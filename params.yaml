# dyngrasp parameters. SI units throughout (m, kg, rad, N, s); the paper's cm are converted.
seed: 2024

scene:
  camera_height_m: 0.5       # overhead camera above the table top
  camera_fovy_deg: 27.0      # 32 x 24 cm of table at 1 mm per native pixel, 1 cm per pooled pixel
  table_friction: 0.5
  object_friction: 0.7
  workspace_half_m: 0.05     # objects are placed with their footprint centre uniform in [-w, w]^2

objects:
  density_kg_m3: [300, 900]  # training shapes: mass = density x volume
  sizes:                     # uniform ranges [low, high], metres
    box: {x: [0.02, 0.10], y: [0.02, 0.10], z: [0.02, 0.10]}
    cylinder: {radius: [0.012, 0.045], length: [0.03, 0.16]}
    sphere: {radius: [0.015, 0.045]}
    prism: {side: [0.03, 0.09], length: [0.04, 0.14]}       # equilateral cross-section
    card: {length: [0.05, 0.09], width: [0.03, 0.06], thickness: [0.001, 0.003]}
    capsule: {radius: [0.008, 0.025], length: [0.05, 0.16]}  # length: end to end
    ellipsoid: {a: [0.015, 0.05], b: [0.015, 0.05], c: [0.015, 0.04]}

world:
  n_perception_objects: 200  # random objects (all types) for the perception accuracy check
  perception_seed: 7
  settle_s: 0.5              # objects settle on the table before the depth image is taken
