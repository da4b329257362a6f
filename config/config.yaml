# aptrack configuration: every choice that Cao & Guo (2015) leave open, each with its reason.
# The reason is the comment on the key's line; the report's table of open choices reads it from here.
# Change a value and run `make report` (or `make report CONFIG=other.yaml`) to rebuild what depends on it.

seed: 20150205  # root of every random stream (np.random.SeedSequence); the paper's date of receipt, an arbitrary fixed value

scenario:
  h: 0.02  # tracker sampling period, s: a 50 Hz fine-tracking camera, typical of lab APT test beds; the paper gives none
  duration_s: 120  # total duration of the five segments, as the paper states
  speed_m_s: 0.2  # spot speed on the wall, m/s: the line segment's speed, held through the circles so the circles' radii are speed / turn rate (1.91 m and 3.82 m)
  heading_deg: 0  # initial direction of motion on the wall, deg from horizontal-right: arbitrary; the paper's Fig. 3 is not in the text
  start_m: [5.36, 4.77]  # initial spot position (y along the wall from the turntable's perpendicular foot, z above the turntable), m: centres the path's 14.5 m x 9.5 m bounding box on the perpendicular
  join: continuous  # how segments join: position, speed and heading continuous (velocity continuous, acceleration jumps), the one reading under which the printed speeds and rates fit together
  geometry:
    L_m: 10.0  # shortest distance from the wall to the turntable, m (eq. 14): a lab wall at which the path stays within about +-36 deg of the perpendicular
    Z1_m: 0.5  # offset of the tracking system from the turntable along the wall, m (eq. 15): the tracker stands beside the laser turntable
  segments:  # the paper's order and rates; durations are not given, only their 120 s total
    - {kind: circle, turn_rate_deg_s: -6, duration_s: 30}  # clockwise 6 deg/s for 30 s: a half turn; the three circles get equal time
    - {kind: line, duration_s: 25}  # uniform line at 0.2 m/s for 25 s (5 m): the remainder of the 120 s after the circles and the acceleration
    - {kind: circle, turn_rate_deg_s: 3, duration_s: 30}  # anticlockwise 3 deg/s for 30 s: a quarter turn
    - {kind: circle, turn_rate_deg_s: -6, duration_s: 30}  # clockwise 6 deg/s for 30 s: a half turn
    - {kind: accel, accel_m_s2: 0.2, duration_s: 5}  # uniformly accelerated line at 0.2 m/s^2 for 5 s (3.5 m, ending at 1.2 m/s): longer would leave any lab wall

measurement:
  meas_std_mrad: 0.2  # white Gaussian noise of the angle sensor per axis, mrad: a spot centroid good to a fifteenth of the 3 mrad FOV; the paper gives none

figures:
  dpi: 150  # resolution of the PNG figures (the SVGs are vector)
