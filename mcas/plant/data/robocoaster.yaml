# KUKA KR500/1 Robocoaster with circular trajectory converter (thesis 3.2, 4.7).
# Geometry from the thesis (eq. 3.2, 3.2.5); the workspace box is an mcatune default:
# the real limits (Pham 2014) are not in the thesis text.
name: robocoaster
ee_initial: [2.678, 0.0, 2.292]   # m, EE start in K_0 (eq. 3.2)
a_E: 0.55                          # m, head above the EE
b_E: 0.35                          # m, head radially outward of the EE
compensate_centripetal: true       # pitch tilt against -R*alpha_dot^2 (thesis 4.1.2, 5.4.3)
pitch_rate_limit: 0.10471975511965977   # rad/s (= omega_th, 6 deg/s)
pitch_accel_limit: 0.2             # rad/s^2 (= omega_dot_th)
pitch_margin: 0.9                  # fraction of the limits the compensation may use
rsi_cycle: 0.012                   # s, KUKA RSI cycle (0.004 optional)
limits:
  x_E: [-3.2, 3.2]
  y_E: [-3.2, 3.2]
  z_E: [1.8, 2.8]
  phi_E: [-0.5, 0.5]
  theta_E: [-0.5, 0.5]
  psi_E: [-3.141592653589793, 3.141592653589793]
  alpha: [-3.141592653589793, 3.141592653589793]
  tilt_max: 0.5235987755982988     # rad, 30 deg (Aubert effect, C2)
# The robot (thesis 3.1): KUKA KR 500-1, standard Denavit-Hartenberg table of the FreeCAD robot
# workbench, src/Mod/Robot/Lib/Kuka/kr500_1.csv (joint angle = theta + rot_dir*q; limits on q).
robot:
  kind: serial
  name: KUKA KR 500-1
  source: FreeCAD robot workbench, src/Mod/Robot/Lib/Kuka/kr500_1.csv
  #     a[mm] alpha[deg] d[mm] theta[deg] rot_dir q_max[deg] q_min[deg] qd_max[deg/s]
  dh:
    - [500,  -90, 1045,    0, -1,  185, -185, 156]
    - [1300,   0,    0,    0,  1,   35, -155, 156]
    - [55,    90,    0,  -90,  1,  154, -130, 156]
    - [0,    -90, -1025,   0,  1,  350, -350, 330]
    - [0,     90,    0,    0,  1,  130, -130, 330]
    - [0,    180, -300,  180,  1,  350, -350, 615]
  qdd_max: [300, 300, 300, 600, 600, 1000]   # deg/s^2, mcatune default (not in the KUKA table)
  q_start: [0, -21.37, -24.26, 0, 45.63, 0]  # deg, thesis eq. 3.1
  flange_to_ee: [0, 0, 0]                    # mm, EE origin in the flange frame (K_E = flange frame)
