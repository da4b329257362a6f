# A cluster-sized run, merged over config/config.yaml (Snakemake's --configfile; `make cluster`
# uses it): every key not set here keeps its default and its reason there. Checked (validated
# and dry-run) by the tests, not run by them: on a 2-core machine it would take days.
monte_carlo:
  runs: 2000  # Tab. 1's Monte Carlo runs: 95% CIs about 4.5 times narrower than on 100 runs
tuning:
  runs: 200  # held-out realisations the Kalman process-noise grid is scored on
  grids:  # the dense grids the default's time budget leaves out (each replaces the default's)
    singer_tuned: {process_noise: [1.0e-7, 1.0e-6, 1.0e-5, 1.0e-4, 1.0e-3, 1.0e-2], tau: [1.0, 3.0, 10.0, 30.0, 100.0]}  # jerk PSD (rad^2/s^5) and time constant (s)
    cs_tuned: {tau: [1.0, 3.0, 10.0, 30.0, 100.0], a_max: [0.002, 0.005, 0.01, 0.02, 0.05, 0.1]}  # time constant (s) and acceleration bound (rad/s^2)
    imm_tuned: {cv_process_noise: [1.0e-10, 1.0e-9, 1.0e-8, 1.0e-7, 1.0e-6, 1.0e-5, 1.0e-4], process_noise: [1.0e-8, 1.0e-7, 1.0e-6, 1.0e-5, 1.0e-4, 1.0e-3]}  # both modes' noise
baselines:  # the baselines' dense sweep: every free parameter of every baseline, the imm's too, and the tuning rule's two-parameter grids (each key adds to or replaces the default's)
  runs: 2000  # Tab. 1's runs (monte_carlo.runs above): the default's 30 are the time budget's
  sweeps:  # as in config/config.yaml; a sweep of two options draws one line per value of the second
    kalman_q: {variant: kalman, grid: {process_noise: [1.0e-8, 1.0e-7, 1.0e-6, 1.0e-5, 1.0e-4, 1.0e-3, 1.0e-2, 1.0e-1]}}  # every decade of the tuning grid
    cv_q: {variant: cv, grid: {cv_process_noise: [1.0e-9, 1.0e-8, 1.0e-7, 1.0e-6, 1.0e-5, 1.0e-4, 1.0e-3, 1.0e-2]}}  # every decade of the tuning grid
    singer_tau: {variant: singer, grid: {tau: [1.0, 3.0, 10.0, 30.0, 100.0]}}  # half-decades
    singer_q: {variant: singer, grid: {process_noise: [1.0e-7, 1.0e-6, 1.0e-5, 1.0e-4, 1.0e-3, 1.0e-2]}}  # Singer's jerk PSD at the configured tau
    singer_grid: {variant: singer, grid: {process_noise: [1.0e-7, 1.0e-6, 1.0e-5, 1.0e-4, 1.0e-3, 1.0e-2], tau: [1.0, 3.0, 10.0, 30.0, 100.0]}}  # the tuning rule's two-parameter grid
    cs_a_max: {variant: cs, grid: {a_max: [0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5]}}  # the bound's decades, densely
    cs_tau: {variant: cs, grid: {tau: [1.0, 3.0, 10.0, 30.0, 100.0]}}  # the time constant at the configured a_max
    cs_grid: {variant: cs, grid: {a_max: [0.002, 0.005, 0.01, 0.02, 0.05, 0.1], tau: [1.0, 3.0, 10.0, 30.0, 100.0]}}  # the tuning rule's two-parameter grid
    ghk_theta: {variant: ghk, grid: {ghk_theta: [0.8, 0.85, 0.88, 0.91, 0.93, 0.95, 0.97]}}  # the tuning grid's every theta
    imm_cv_q: {variant: imm, grid: {cv_process_noise: [1.0e-10, 1.0e-9, 1.0e-8, 1.0e-7, 1.0e-6, 1.0e-5, 1.0e-4]}}  # the quiet mode's noise (the imm costs about four linear filters a point: here, not in the default)
    imm_q: {variant: imm, grid: {process_noise: [1.0e-8, 1.0e-7, 1.0e-6, 1.0e-5, 1.0e-4, 1.0e-3]}}  # the maneuvering mode's noise
    imm_grid: {variant: imm, grid: {cv_process_noise: [1.0e-10, 1.0e-9, 1.0e-8, 1.0e-7, 1.0e-6, 1.0e-5, 1.0e-4], process_noise: [1.0e-8, 1.0e-6, 1.0e-4]}}  # both modes' noise together
sweeps:
  runs: 500  # runs per sweep point and fault scenario
  points:  # dense sweeps: each replaces the default's list of that name
    sampling_period:
      - {frames.period_s: 0.005}
      - {frames.period_s: 0.01}
      - {frames.period_s: 0.04}
      - {frames.period_s: 0.05}
      - {frames.period_s: 0.1}
    sensor_noise:
      - {measurement.meas_std_mrad: 0.025, trackers.meas_std: 2.5e-5}
      - {measurement.meas_std_mrad: 0.05, trackers.meas_std: 5.0e-5}
      - {measurement.meas_std_mrad: 0.1, trackers.meas_std: 1.0e-4}
      - {measurement.meas_std_mrad: 0.4, trackers.meas_std: 4.0e-4}
      - {measurement.meas_std_mrad: 0.8, trackers.meas_std: 8.0e-4}
      - {measurement.meas_std_mrad: 1.6, trackers.meas_std: 1.6e-3}
    kalman_process_noise:
      - {variants.kalman.process_noise: 1.0e-9}
      - {variants.kalman.process_noise: 1.0e-8}
      - {variants.kalman.process_noise: 1.0e-7}
      - {variants.kalman.process_noise: 1.0e-6}
      - {variants.kalman.process_noise: 1.0e-5}
      - {variants.kalman.process_noise: 1.0e-3}
      - {variants.kalman.process_noise: 1.0e-2}
      - {variants.kalman.process_noise: 1.0e-1}
    pf_process_noise:
      - {trackers.pf_process_noise: 1.0e-7}
      - {trackers.pf_process_noise: 1.0e-6}
      - {trackers.pf_process_noise: 1.0e-5}
      - {trackers.pf_process_noise: 1.0e-3}
      - {trackers.pf_process_noise: 1.0e-2}
      - {trackers.pf_process_noise: 1.0e-1}
    forgetting:
      - {trackers.forgetting: 0.9}
      - {trackers.forgetting: 0.95}
      - {trackers.forgetting: 0.98}
      - {trackers.forgetting: 0.995}
      - {trackers.forgetting: 0.998}
      - {trackers.forgetting: 0.999}
    forgetting_directional:  # the forgetting sweep again with directional forgetting and no wind-up guard: the default's guard fixes the memory at about 1150 rows whatever r (the section on the identification's memory), so the sweep above measures the guard; here r sets the memory (the PF on its numpy engine, which runs this mode)
      - {trackers.forgetting: 0.9, trackers.forgetting_mode: directional, trackers.rls_windup_factor: null}
      - {trackers.forgetting: 0.95, trackers.forgetting_mode: directional, trackers.rls_windup_factor: null}
      - {trackers.forgetting: 0.98, trackers.forgetting_mode: directional, trackers.rls_windup_factor: null}
      - {trackers.forgetting: 0.99, trackers.forgetting_mode: directional, trackers.rls_windup_factor: null}
      - {trackers.forgetting: 0.995, trackers.forgetting_mode: directional, trackers.rls_windup_factor: null}
      - {trackers.forgetting: 0.998, trackers.forgetting_mode: directional, trackers.rls_windup_factor: null}
      - {trackers.forgetting: 0.999, trackers.forgetting_mode: directional, trackers.rls_windup_factor: null}
    particles:
      - {trackers.n_particles: 100}
      - {trackers.n_particles: 300}
      - {trackers.n_particles: 3000}
      - {trackers.n_particles: 10000}
    identification:  # as the default's was: what feeds eq. (5)-(6), and how eq. (10) is solved
      - {trackers.identify_from: filtered}  # the PF's own estimates instead of raw samples
      - {trackers.estimator: iv}  # instrumental variables, free of the errors-in-variables bias
    state_prior:  # the initial state's uncertainty
      - {trackers.prior_std: [2.0e-3, 0.2, 0.05]}  # ten times the angle, four times the rate, five times the acceleration
trajectories:
  cbers2:  # the default's satellite, the whole pass instead of the 120 s around its culmination
    source: tle  # as in config/config.yaml
    catalog: 28057  # CBERS 2 in sgp4's verification TLEs
    station: [-22.6847, -44.9845, 570.0]  # Cachoeira Paulista, Brazil (deg, deg, m)
    min_elevation_deg: 10  # from the rise through 10 deg to the set through it
    pass: 0  # the first pass after the epoch, through the keyhole
    window_s: null  # the whole pass (the default keeps the 120 s around the culmination)
    window_rule: null  # no rule: the whole pass
loop:
  variants: [rls_pf, kalman, rls_kf, rls_pf_fixed, kalman_tuned, rls_pf_plain, cv, cv_tuned, singer, singer_tuned, cs, cs_tuned, imm, imm_tuned, ghk, ghk_tuned, oracle]  # every variant in the closed loop
  sweeps:  # the default's closed-loop sweeps and the points its time budget leaves out
    bandwidth:
      - {loop.bandwidth_hz: 2.0}  # a sluggish turntable
      - {loop.bandwidth_hz: 10.0}  # a fast gimbal, a fifth of the frame rate
    feedforward:
      - {loop.feedforward: false}  # position-only set-point
    latency:
      - {loop.latency_frames: 3}  # a slower camera readout
    startup:
      - {loop.startup_s: 1.0}  # a longer software start-up
    initial_offset:  # the coarse-to-fine hand-over error (the start-up's initial offset, beside the start-up latency)
      - {loop.initial_offset: 0.0}  # handed over on the target: the start-up latency alone
      - {loop.initial_offset: 2.5e-3}  # near the 3 mrad zone's edge on each axis (3.5 mrad radial): out of lock at the start
    camera_fov:
      - {loop.fov_camera: 3.0e-3}  # the paper's 3 mrad as the camera's own field of view
    frame_rate:
      - {frames.period_s: 0.01}  # 100 Hz
      - {frames.period_s: 0.04}  # 25 Hz
real_motion:
  untracked: []  # the paper's path tracked here too, on the trajectories' own noise
  variants: [rls_pf, kalman, rls_kf, rls_pf_plain, rls_pf_fixed]  # the identification inside a Kalman filter, the PF without its robustness steps and without identification too
  closed:
    variants: [rls_pf, kalman, rls_kf, rls_pf_plain, rls_pf_fixed, oracle]  # every open-loop tracker and the oracle in the closed loop
  interpolation:
    runs: 30  # every open-loop run
    variants: [rls_pf, kalman, rls_kf, rls_pf_plain, rls_pf_fixed]  # every open-loop tracker
identification:  # the full identification study (each key replaces the default's)
  runs: 100  # paired runs per path: CIs about five times narrower than the default's 4
  closed: true  # every variant in the closed loop too, as the default: the full study's verdict in both loops
  strides: [1, 2, 5, 10, 15, 25, 35, 50]  # dense selection steps, 0.02 to 1 s
  stride_variants: [rls_kf_stride, rls_kf_bc, rls_kf_directional]  # the online identification at every selection step with each estimator that runs there: plain least squares (its bias against M), bias compensation, and directional forgetting without the guard
  control: {a: -0.5, b: 0.01, duration_s: 60, runs: 200, lengths_s: [10, 20, 30, 60], noise_mrad: [0.05, 0.2, 1.0]}  # the default's control on ten times the runs, more lengths and a quarter of the sensor's noise too
  paths:  # the default's two model paths, longer, and the paper's path and the faster one
    paper: {kind: wall, window_s: [0, 120], rate_scale: 1}  # the paper's whole path
    fast: {kind: wall, window_s: [0, 30], rate_scale: 5}  # the paper's first circle with five times the angles: its 6 deg/s read as the turntable's slew rate (about five times our rates); longer windows of the scaled path leave the elevation's range
    singer: {kind: singer, duration_s: 60, segment_s: 15, tau_s: 2.0, accel_mrad_s2: 50}  # four manoeuvres of 50 mrad/s^2 decaying with tau = 2 s, in 15 s segments (the 1 s selection step's rows span 5 s: 10 s of rows inside each segment, the default's 7.5 s and more)
    jerk: {kind: jerk, duration_s: 60, segment_s: 15, jerk_mrad_s3: 0.5}  # constant jerk of 0.5 mrad/s^3 in 15 s segments over the whole sign pattern +, -, -, +: 10 s of rows inside each segment at the 1 s selection step; the jerk scaled so that the rate stays bounded (its peak j L^2 = 112 mrad/s, the paper's 6 deg/s) and returns to 0 at the end
  variants:  # every variant: the baselines, the release's identification, and each reading that avoids the bias, in the Kalman filter and in the PF (the numpy engine: the compiled one refuses the stride)
    kalman: {}  # constant acceleration
    cv: {}  # constant velocity
    singer: {}  # Singer's fixed (a, 0)
    cs: {}  # the current statistical model
    rls_pf: {}  # the paper's method as the release runs it
    rls_kf: {}  # the release's identification in a Kalman filter
    rls_kf_literal: {method: rls_kf, rls_prior_std: null, rls_windup_factor: null, a_bounds: null, identify_gate: null}  # eq. (9)-(10) literally
    rls_kf_stride: {method: rls_kf, identify_stride: 50, forgetting: 0.998}  # rows on samples 1 s apart
    rls_kf_bc: {method: rls_kf, identify_stride: 50, forgetting: 0.998, estimator: bias_compensated}  # and the noise's moments removed
    rls_kf_directional: {method: rls_kf, identify_stride: 50, forgetting: 0.998, forgetting_mode: directional, rls_windup_factor: null}  # directional forgetting in place of the guard
    rls_pf_bc: {method: rls_pf, identify_stride: 50, forgetting: 0.998, estimator: bias_compensated}  # the bias-compensated identification driving the paper's PF
    joint_pf: {method: joint_pf, n_particles: 2000}  # state and (a, b) in one particle filter: twice the PF's particles for the two dimensions more
    joint_pf_narrow: {method: joint_pf, n_particles: 2000, prior_std: [2.0e-4, 0.05, 0.01]}  # the same from the trackers section's hand-over prior, whose acceleration std (10 mrad/s^2) puts the singer path's initial 50 mrad/s^2 at five std: what the study's prior_std changes
  verdict:  # [without identification, with it]
    - [kalman, rls_kf]  # the release's identification
    - [kalman, rls_kf_literal]  # eq. (10) as printed
    - [kalman, rls_kf_stride]  # the coarser selection step
    - [kalman, rls_kf_bc]  # bias compensation
    - [kalman, rls_kf_directional]  # directional forgetting
    - [singer, rls_kf_bc]  # against Singer's fixed model
    - [cs, rls_kf_bc]  # against the current statistical model
    - [kalman, rls_pf]  # the paper's own pair
    - [kalman, rls_pf_bc]  # the paper's pair with the bias removed
    - [kalman, joint_pf]  # the joint particles
    - [singer, joint_pf]  # against Singer's fixed model
    - [kalman, joint_pf_narrow]  # the joint particles from the trackers section's narrow prior
airborne:  # the full moving-base matrix: every closed-loop variant, every stabilisation mode, on 100 paired runs, with sweeps
  runs: 100  # Tab. 1's closed-loop runs (monte_carlo.runs above is larger): intervals as narrow as the still loop's own
  platform: aircraft  # as in config/config.yaml
  stabilisation: [inertial, feedforward, encoder]  # every mode, the airframe-rate feed-forward too
  variants: [rls_pf, kalman, rls_kf, rls_pf_fixed, kalman_tuned, rls_pf_plain, cv, cv_tuned, singer, singer_tuned, cs, cs_tuned, imm, imm_tuned, ghk, ghk_tuned, oracle]  # every closed-loop variant (loop.variants above)
  divergence_mrad: 2.0  # as in config/config.yaml
  threshold_db: 3.0  # as in config/config.yaml
  handover:  # the two-stage sensor's full matrix: every stabilisation mode, 100 runs, the whole path
    runs: 100  # Tab. 1's closed-loop runs
    duration_s: 120.0  # the whole path: a spot lost by a single camera stays lost for the rest of it
    conditions: [still, inertial, feedforward, encoder]  # the still base and every mode on the aircraft
    variants: [rls_pf, kalman, kalman_tuned, rls_pf_plain, oracle]  # the paper's pair, the tuned baseline, the PF without its re-initiation (a resumed tracker with no gate of its own), the oracle
    handbacks: [reinit, resume]  # the re-initialised default beside the resumed state, paired, for what the choice changes (config/config.yaml runs the default alone, for its time budget)
    cases:  # as in config/config.yaml, plus the plain start, a short blackout and a longer one
      plain: {}  # Tab. 1's own start (1 mrad offset, no blackout): the trackers on the whole path with and without the two-stage sensor
      offset: {loop.initial_offset: 1.5e-2}  # 21 mrad radial, inside the coarse field only
      blackout: {loop.blackout_s: [5.0, 6.0]}  # 1 s hidden once tracking has settled
      short_blackout: {loop.blackout_s: [5.0, 5.3]}  # 0.3 s: the tracker's coast should bridge it
      long_blackout: {loop.blackout_s: [30.0, 33.0]}  # 3 s, on a later stretch of the path
  matrix:  # every closed-loop variant in every condition, single camera and two-stage, 100 runs, the whole path
    runs: 100  # Tab. 1's closed-loop runs
    duration_s: 120.0  # the whole path
    conditions: [still, inertial, feedforward, encoder]  # the still base and every mode on the aircraft
    variants: [rls_pf, kalman, rls_kf, rls_pf_fixed, kalman_tuned, rls_pf_plain, cv, cv_tuned, singer, singer_tuned, cs, cs_tuned, imm, imm_tuned, ghk, ghk_tuned, oracle]  # every closed-loop variant (loop.variants above)
  sweeps:  # each point reruns the study, still and moving, at its settings
    vibration:  # the vibration's level: the broadband part and the lines scaled together
      - {platforms.aircraft.vibration_urad: 100.0, platforms.aircraft.lines: [{f_hz: 12.0, urad: 130.0, width_hz: 0.5}, {f_hz: 60.0, urad: 70.0, width_hz: 1.0}]}  # about three times the default: a rougher airframe
      - {platforms.aircraft.vibration_urad: 300.0, platforms.aircraft.lines: [{f_hz: 12.0, urad: 400.0, width_hz: 0.5}, {f_hz: 60.0, urad: 200.0, width_hz: 1.0}]}  # ten times: a helicopter-class environment
    wander:  # the attitude wander: what the encoder servo's tracker must follow
      - {platforms.aircraft.wander_mrad: 10.0}  # about half a degree: moderate turbulence
    bandwidth:  # the servo's bandwidth sets both its rejection (Kp, Kv) and its lag
      - {loop.bandwidth_hz: 2.0}  # a sluggish gimbal
      - {loop.bandwidth_hz: 10.0}  # a fast gimbal, a fifth of the frame rate
