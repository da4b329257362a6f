# aptrack configuration: every choice that Cao & Guo (2015) leave open, each with its reason.
# The reason is the comment on the key's line; the report's table of open choices reads it from here.
# Change a value and run `make report` (or `make report CONFIG=other.yaml`) to rebuild what depends on it.

seed: 20150205  # root of every random stream (np.random.SeedSequence); the paper's date of receipt, an arbitrary fixed value

frames:  # the fine camera's frames, which clock every stage: the trajectory's samples, the measurements, every tracker's step and the closed loop's camera (the paper's h)
  period_s: 0.02  # frame period h, s: a 50 Hz fine-tracking camera, typical of lab APT test beds; the paper gives none

# the paper's path on the wall (Sec. 3, eq. (14)-(15)), sampled at frames.period_s
scenario:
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
  faults: {}  # measurement faults applied to every run (aptrack.measure; kinds dropout, blackout, outliers, student_t as in the faults section below): none, the paper's clean sensor; the faults section runs each fault as its own scenario

trackers:  # shared by every tracker unless a variant overrides it; SI units (rad, s)
  meas_std: 2.0e-4  # measurement noise std the trackers assume, rad: the sensor's own (measurement.meas_std_mrad), a tracker that knows its sensor
  process_noise: 1.0e-4  # PSD q of the jerk noise n(t), rad^2/s^5, for every third-order tracker (rls_pf, kalman, rls_kf, singer, the imm's kalman mode, and the model ghk's gate assumes; cv and cs have their own noise below): the acceleration of a white-jerk model wanders by sqrt(q t), 10 mrad/s^2 in 1 s, the order of the path's largest angular acceleration (17 mrad/s^2 when the last segment starts)
  process_noise_model: held  # n(t) held over each step, entering like b (rank one, as the paper's eq. 3 discretises); exact = the full-rank white-noise integral (Kalman filters only)
  prior_std: [2.0e-4, 0.05, 0.01]  # initial state std about (first measurement, 0, 0): angle as the sensor, rate 50 mrad/s and acceleration 10 mrad/s^2 (2.5x and 0.6x the path's largest), the hand-over from acquisition
  n_particles: 1000  # particles of the PF: the usual order for a 3-state bootstrap filter; the count sweep shows what fewer or more do
  resampling: systematic  # resampling scheme (systematic, stratified, residual, multinomial): systematic has the lowest variance of the cheap schemes
  resample_threshold: 0.5  # resample when ESS < 0.5 N, the customary trigger (Doucet & Johansen; Chopin's particles)
  forgetting: 0.99  # forgetting factor r of eq. (9): a nominal memory of 1/(1-r) = 100 samples (2 s), shorter than every segment (5-30 s) and long enough to average the noise; the wind-up guard below can shorten or lengthen what is left of it (the report's identification section computes the memory both give)
  alpha: 1.0  # alpha of eq. (9): scales every weight alike and cancels out of eq. (10)
  identify_from: measurements  # what feeds eq. (5)-(6): the raw measured angles, the paper's "sequence dynamic observation X(k)"; filtered = the filter's own estimates
  estimator: ls  # how eq. (10) is solved: ls = the paper's weighted least squares (recursive); iv = instrumental variables, free of the raw samples' errors-in-variables bias; bias_compensated = least squares with the white sensor noise's moments (from meas_std) removed
  identify_stride: 1  # the regression's selection step M, frames: eq. (5)-(6) on samples M frames apart (the paper's "h denotes the selection step" read as M h); 1 = consecutive frames, the reading the paper's Tab. 1 and ours start from; a larger M shrinks the errors-in-variables ceiling 5/(16 M h) and grows the signal as (M h)^2 (the identification section sweeps it)
  forgetting_mode: exponential  # eq. (9)'s forgetting r^(m-k) on every direction of (a, b), as printed; directional = only the information along each row's direction is forgotten, so nothing winds up and no guard is needed (the forgetting factor then sets the memory)
  rls_prior: [0.0, 0.0]  # (a, b) before identification: the constant-acceleration model, the Kalman baseline's
  rls_prior_std: [1.0, 0.01]  # prior std of (a, b), 1/s and rad/s^3: Singer time constants of order 1 s, jerk of order 10 mrad/s^3 (5x the path's largest); the RLS prior covariance follows from it and the sensor noise; null = a diffuse start (eq. 10 on the rows alone)
  rls_windup_factor: 1.0  # wind-up guard: no eigenvalue of the RLS covariance above this times the prior's largest, i.e. never less certain than before any data: a direction the rows do not excite cannot wind up, and (a, b) cannot swing with the noise faster than the prior allows, which the PF's transition relies on (tests/test_faults.py checks both); null = no guard, as eq. (10)
  a_bounds: [-20.0, 0.0]  # the a that may set the transition, 1/s: a <= 0 (an acceleration growing exponentially is no platform's motion), a >= -20 (time constants of 50 ms and more); b follows a onto the bound; null = no bounds, as eq. (10)
  b_bounds: null  # bounds on b, rad/s^3: none
  joint_discount: 0.99  # joint_pf: Liu and West's discount factor delta of the (a, b) kernel (shrinkage s = (3 delta - 1) / (2 delta)), the top of the 0.95-0.99 they recommend: at 50 Hz the kernel acts every 20 ms, and the largest delta moves each particle least per step (a tenth of the cloud's spread) while still keeping the cloud from collapsing onto a few copies; 1 = no move
  joint_prior_std: [1.0, 0.01]  # joint_pf: std of the (a, b) particles about rls_prior at the hand-over, 1/s and rad/s^3: the same prior belief as rls_prior_std's (Singer time constants of order 1 s, jerk of order 10 mrad/s^3)
  fixed_params: null  # (a, b) with identification switched off; null = identify (the rls_pf_fixed variant sets it)
  kalman_params: [0.0, 0.0]  # (a, b) of the Kalman baseline: the constant-acceleration model, the usual third-order tracking filter
  regularisation: 1.0  # regularised PF (Musso, Oudjane & Le Gland 2001): a Gaussian-kernel jitter after each resampling at this multiple of the optimal bandwidth; resampled copies are identical, and a process noise this small barely spreads them again, so without a jitter the cloud can collapse onto a few points (sample impoverishment); 1 = the kernel's optimal bandwidth, no tuning of ours (0 = the plain bootstrap PF)
  likelihood: gaussian  # the PF's measurement likelihood: gaussian = the sensor model; student_t = a robust Student-t of the same scale (meas_std), for outliers and heavy-tailed noise (the fault scenarios show what it buys)
  identify_gate: 10.0  # validation gate of the identification's feed, in predictive std (sqrt(prediction variance + meas_std^2)): a measurement farther than that from the prediction is not fed to eq. (5)-(6); 10 std is a tail probability of about 1e-23 for Gaussian noise, so it leaves the sensor's noise alone, yet keeps one gross outlier (1e200 rad, say) from throwing (a, b) off for good; a filter made overconfident by a wrong model would gate its own identification (the positive-control tests switch it off); null = feed everything, as the paper
  identify_fill: prediction  # a sample missing from the identification's feed (a dropout) or gated out by identify_gate is replaced by the filter's predicted angle, so that the regressor rows go on; skip = drop every row that would use it (the previous release), which under dropouts lets b drift (tests/test_faults.py measures it)
  likelihood_df: 3.0  # degrees of freedom of the student_t likelihood: 3, the heaviest tails with a finite variance
  pf_process_noise: null  # the PF's own process noise PSD, rad^2/s^5; null = process_noise, the same model as the Kalman filter
  innovation_gate: 10.0  # every tracker's validation gate, in predictive std (sqrt(prediction variance + meas_std^2)): a measurement farther than that is not used and the filter coasts, so that a gross outlier cannot enter the state; 10 std never rejects Gaussian noise (p ~ 1e-23) yet rejects a false centroid of a few FOVs; null = use everything, as the paper
  reacquire_after: 5  # that many gated measurements in a row (0.1 s) mean the filter, not the sensor, is wrong (a lost track, a maneuver it cannot follow): it is re-initialised on them by two-point initiation; five outliers in a row at a 1% outlier rate would take 1e10 frames; null = never
  rescue_ess: 0.02  # an update leaving the PF's effective sample size below this fraction of N means the measurement lies in the cloud's tail (after a gap, a fast maneuver, a wrong identified model) and the particle approximation has collapsed: the update is redone as the Gaussian (Kalman) update of the predicted cloud's mean and covariance, and the cloud redrawn from it; null = never (the plain bootstrap PF)
  cv_process_noise: 1.0e-5  # PSD of the white acceleration of the constant-velocity model (cv, the imm's cv mode), rad^2/s^3: the velocity change over a frame, sqrt(q h) = 0.45 mrad/s, of the order of the path's largest angular acceleration times h (17 mrad/s^2 x 0.02 s = 0.34 mrad/s), Bar-Shalom's rule for a nearly-constant-velocity filter; cv_tuned takes the tuning rule's
  tau: 10.0  # maneuver time constant of the Singer and current-statistical models (a = -1/tau), s: the path's angular acceleration turns with the heading, by 1 rad in 9.5 s on the 6 deg/s circles; Singer's stationary acceleration std is then sqrt(q tau / 2) = 22 mrad/s^2, the order of the path's largest (17)
  a_max: 0.05  # largest angular acceleration the current statistical model expects, rad/s^2: three times the path's largest (17 mrad/s^2), Zhou's bound on the maneuver, set above what occurs
  ghk_gains: null  # [g, h, k] of the alpha-beta-gamma tracker in filterpy's convention (x += g y, dx += h y / dt, ddx += 2 k y / dt^2); null = the critically damped gains of ghk_theta
  ghk_theta: 0.91  # critical-damping parameter of the ghk gains (g = 1 - theta^3, h = 1.5 (1 - theta^2)(1 - theta), k = 0.5 (1 - theta)^3): 0.91 gives g = 0.246, the position gain of the default kalman's steady state, i.e. the same bandwidth from the classical one-parameter family
  modes: [{method: cv}, {method: kalman}]  # the imm's modes: a quiet constant-velocity mode (cv_process_noise) and the constant-acceleration kalman (process_noise) for the turns and the acceleration, the textbook pair for a target that alternates between cruising and maneuvering (Bar-Shalom, Li & Kirubarajan, Sec. 11.7); each mode takes this section's options unless its spec overrides them
  mode_transition: [[0.99, 0.01], [0.01, 0.99]]  # the imm's per-frame mode transition matrix, row-stochastic (M[i][j] = P(i -> j)): a mean sojourn of 100 frames (2 s), shorter than every segment (5-30 s) so a switch is followed within a segment
  mode_prior: [0.5, 0.5]  # the imm's mode probabilities at the hand-over: no preference

tuning:  # the tuned-fair baselines: one stated, tracker-blind rule, applied on runs never used for Tab. 1: every combination of a variant's candidates below runs on the held-out runs, the smallest mean RMSE on metrics.tab1_axis wins (no other tracker enters)
  runs: 20  # held-out noise realisations (their own seed stream) the grids are scored on
  grids:  # per tuned variant, the candidates of each option it sets to `tuned`, in the option's unit; each grid spans the plausible range, decades for noise intensities
    kalman_tuned: {process_noise: [1.0e-8, 1.0e-7, 1.0e-6, 1.0e-5, 1.0e-4, 1.0e-3, 1.0e-2, 1.0e-1]}  # the paper's baseline, model unchanged: q, rad^2/s^5, a decade apart
    cv_tuned: {cv_process_noise: [1.0e-9, 1.0e-8, 1.0e-7, 1.0e-6, 1.0e-5, 1.0e-4, 1.0e-3, 1.0e-2]}  # acceleration PSD, rad^2/s^3, a decade apart around the rule of thumb (1e-5)
    singer_tuned: {process_noise: [1.0e-6, 1.0e-4, 1.0e-2], tau: [1.0, 10.0, 100.0]}  # jerk PSD (rad^2/s^5) and time constant (s): tau from a second (a turn's onset) to beyond the whole 120 s path (Singer tends to the kalman's constant acceleration)
    cs_tuned: {tau: [1.0, 10.0, 100.0], a_max: [0.005, 0.02, 0.1]}  # time constant (s) and acceleration bound (rad/s^2): a_max from a tenth of the path's largest acceleration (17 mrad/s^2) to six times it
    ghk_tuned: {ghk_theta: [0.8, 0.85, 0.88, 0.91, 0.93, 0.95, 0.97]}  # critical-damping theta: memories from about 5 to 33 frames
    imm_tuned: {cv_process_noise: [1.0e-10, 1.0e-8, 1.0e-6, 1.0e-4], process_noise: [1.0e-8, 1.0e-6, 1.0e-4]}  # the two modes' noise, a decade apart: a quiet cv mode (rad^2/s^3) and a maneuvering kalman mode (rad^2/s^5)

baselines:  # the baselines' parameter sweep (aptrack.baselines.sweep, one job): Tab. 1's indicators of each baseline, open loop, at each value of its free parameters; a point at the variant's configured setting is read from Tab. 1's own per-run indicators (the same numbers), not rerun
  runs: 30  # the first 30 of Tab. 1's runs, the same at every point (paired), as the sensitivity sweeps: a t interval near its normal limit; config/large.yaml sweeps on Tab. 1's runs
  sweeps:  # name: a variant and the values of some of its options (every combination is a point; its other options as configured). The default moves each baseline's main free parameter alone, through its configured value (the time budget); config/large.yaml adds the other parameters, the imm and the tuning rule's two-parameter grids
    kalman_q: {variant: kalman, grid: {process_noise: [1.0e-8, 1.0e-6, 1.0e-4, 1.0e-2]}}  # the paper's baseline's jerk PSD (rad^2/s^5), two decades apart across the tuning grid's span, through the configured 1e-4
    cv_q: {variant: cv, grid: {cv_process_noise: [1.0e-9, 1.0e-7, 1.0e-5, 1.0e-3]}}  # the constant-velocity filter's acceleration PSD (rad^2/s^3), two decades apart across its tuning grid, through the configured 1e-5: the candidate for the paper's Kalman row
    singer_tau: {variant: singer, grid: {tau: [1.0, 10.0, 100.0]}}  # Singer's time constant (s) at the configured q: a turn's onset, the configured 10 s, beyond the whole path (the constant-acceleration limit)
    cs_a_max: {variant: cs, grid: {a_max: [0.005, 0.05, 0.5]}}  # the current statistical model's acceleration bound (rad/s^2) at the configured tau: a decade either side of the configured 0.05, from a third of the path's largest acceleration to thirty times it
    ghk_theta: {variant: ghk, grid: {ghk_theta: [0.8, 0.91, 0.97]}}  # the fixed-gain tracker's critical-damping theta: the ends of its tuning grid (memories of 5 and 33 frames) and the configured 0.91

monte_carlo:
  runs: 100  # independent measurement-noise realisations per tracker, every tracker on the same ones (paired): a 95% CI of about +-0.2 standard deviations

variants:  # the trackers the pipeline runs: a method and overrides of the trackers section
  rls_pf: {method: rls_pf}  # the paper's method: identified (a, b) driving a bootstrap particle filter
  kalman: {method: kalman}  # the paper's baseline: a constant-acceleration Kalman filter
  rls_kf: {method: rls_kf}  # the same identification driving a Kalman filter: what the particle filter adds
  rls_pf_fixed: {method: rls_pf, fixed_params: [0.0, 0.0]}  # the paper's PF with identification off: what the identification adds
  kalman_tuned: {method: kalman, process_noise: tuned}  # the Kalman baseline with q chosen by the tuning rule above: does the advantage survive a tuned baseline?
  rls_pf_plain: {method: rls_pf, innovation_gate: null, reacquire_after: null, rescue_ess: null, identify_fill: skip}  # the paper's PF as the previous release ran it (no innovation gate, re-initiation or collapse rescue; rows with a missing sample skipped): what the robustness steps change
  cv: {method: cv}  # constant-velocity Kalman filter at the rule-of-thumb q (trackers.cv_process_noise): the usual weaker baseline, a candidate for the paper's Kalman row
  cv_tuned: {method: cv, cv_process_noise: tuned}  # the same with its q chosen by the tuning rule
  singer: {method: singer}  # Singer's model (eq. 2 with a = -1/tau, b = 0): the fixed choice of the a that rls_pf identifies
  singer_tuned: {method: singer, process_noise: tuned, tau: tuned}  # Singer with q and tau chosen by the tuning rule: the best fixed (a, 0)
  cs: {method: cs}  # the current statistical model (a = -1/tau, b = a_hat/tau, adaptive noise): the heuristic choice of both a and b
  cs_tuned: {method: cs, tau: tuned, a_max: tuned}  # the same with tau and a_max chosen by the tuning rule
  imm: {method: imm}  # interacting multiple models, cv + kalman (trackers.modes): the maneuver filter the paper dismisses as too heavy
  imm_tuned: {method: imm, cv_process_noise: tuned, process_noise: tuned}  # the imm with both modes' noise chosen by the tuning rule
  ghk: {method: ghk}  # alpha-beta-gamma with critically damped gains at the kalman's bandwidth: the fixed-gain tracker the paper names
  ghk_tuned: {method: ghk, ghk_theta: tuned}  # the same with theta chosen by the tuning rule

loop:  # the closed pointing loop (aptrack.loop): camera, tracker and gimbal servo stepped together, frame by frame, on Tab. 1's runs and noise
  mode: closed  # the loop whose Tab. 1 leads the report and the verdict: the paper's test bed follows a spot with a 3 mrad fine-tracking camera and lost lock "in initial stage of tracking", which only a closed loop can do (its response time and lose-tracking are zero by construction in the open loop); open = the estimator alone, reported beside it
  variants: [rls_pf, kalman, rls_kf, kalman_tuned, rls_pf_plain, oracle]  # the paper's pair, the identification inside a Kalman filter, the tuned Kalman, the previous release's PF and the oracle (the true angle and rate as the command): the floor that separates the servo's own lag from what each tracker adds; config/large.yaml runs every variant, the baselines too (the default's time budget)
  bandwidth_hz: 5.0  # closed-loop -3 dB bandwidth of each gimbal axis: a lab turntable of 2015 has a few Hz; a tenth of the 50 Hz frame rate, the usual ceiling for a sampled loop
  damping: 0.7071  # maximally flat (Butterworth) response, the usual servo choice
  time_constant_s: 0.1  # mechanical time constant of motor plus loaded turntable, plant 1/(s (T s + 1)): of order 0.1 s for a direct-drive lab table
  servo_rate_hz: 1000.0  # the digital servo's update rate: 1 kHz, 20 updates per camera frame, usual for a turntable's inner loop
  feedforward: true  # the tracker's rate enters as velocity feed-forward (composite control, usual in APT servos): no steady lag on a constant rate; a position-only loop low-pass filters the trackers' differences
  latency_frames: 1  # frames from exposure to tracker: the camera reads out and centroids a frame during the next
  latency_compensation: true  # the command is the tracker's state carried by its own model to the time it acts (mid-frame of the frame it is held over), not the stale one-step prediction
  fov_camera: 5.0e-3  # camera half-angle, rad: the paper's "3 mrad field of view in fine tracking" read as Tab. 1's lock threshold (metrics.fov_mrad) and the camera as wider, so a spot out of lock is still measured; a 3 mrad camera is the stress reading
  startup_s: 0.2  # software start-up before the first command (camera on, first centroid, tracker initialised), the paper's "program running reaction in initial stage of tracking": the gimbal holds meanwhile
  initial_offset: 1.0e-3  # pointing minus truth at t = 0 on each axis, rad: the coarse-to-fine hand-over error, a third of the 3 mrad zone
  rate_limit: 1.0  # gimbal speed limit, rad/s (57 deg/s): a lab turntable's; null = none
  accel_limit: 5.0  # gimbal acceleration limit, rad/s^2 (290 deg/s^2): a lab turntable's; null = none
  platform: null  # the gimbal's base: null = the lab's still test bed (the paper's); a name of the platforms section puts the terminal on that moving base (aptrack.airborne)
  stabilisation: inertial  # on a moving base, what the servo's loops close on: inertial = a rate gyro on the load and an attitude reference (what stabilised airborne gimbals use, since the encoder measures the angle from a moving base); feedforward = inertial plus the airframe's measured rate fed forward against the drag of the base; encoder = the lab servo unchanged, holding the angle relative to the aircraft
  base_rate_bandwidth_hz: 50.0  # bandwidth of the airframe rate sensor the feedforward mode reads: an inertial unit's rate output is filtered to tens of Hz
  sensor: single  # the cameras (aptrack.twostage): single = the fine camera alone, the paper's test bed; two_stage = a wide coarse camera beside it that acquires and re-acquires the spot, driving the gimbal while the fine camera has lost it (the tracker is fed by the fine camera only)
  coarse_fov: 2.5e-2  # the coarse camera's half-angle, rad (25 mrad, a 2.9 deg field): five times the fine field, eight times the aircraft's attitude wander, and wide enough for the open-loop pointing error of a terminal cued by navigation data (a few mrad to a degree)
  coarse_meas_std: 1.0e-3  # the coarse camera's noise per axis, rad: five times the fine camera's 0.2 mrad, the same centroiding on pixels five times larger (the field five times wider on a sensor of the same size)
  coarse_rate_hz: 10.0  # the coarse camera's frame rate, Hz: acquisition cameras expose longer for a dim beacon in a wide field; five fine frames per coarse frame
  coarse_latency_frames: 1  # coarse frames from exposure to centroid (100 ms): read out and centroided during the next, as the fine camera
  coarse_process_noise: 1.0e-4  # white-acceleration PSD of the coarse loop's alpha-beta filter, rad^2/s^3: sqrt(q) = 10 mrad/s^2 per root second, the order of the path's largest acceleration (17 mrad/s^2); its gains (alpha 0.55, beta 0.21) leave 0.4 mrad of lag at that acceleration and 0.7 mrad of noise, both well inside the 5 mrad fine field it must hand the spot to
  lose_frames: 5  # fine frames in a row without a fine measurement before the coarse camera takes the gimbal (0.1 s, one coarse frame): a short fade does not hand over, a lost spot does before the tracker's coasting carries it far
  regain_frames: 10  # fine frames in a row with a fine measurement before the tracker takes the gimbal back (0.2 s): long enough for a re-initialised tracker to have filtered nine fine frames, and for a resumed one, longer than the trackers' re-initiation (reacquire_after 5 plus the latency), so a tracker whose coasted estimate went stale has re-initialised on the fine spot by then; twice lose_frames, so a spot grazing the fine field's edge does not chatter between the cameras
  handback: reinit  # what the tracker takes the gimbal back with once the fine camera has the spot again: reinit = a new hand-over on the fine frames of the count (the coarse camera took over because the line of sight left the spot by more than the fine field, so the tracker's coasted state was shown wrong by more than its covariance allows; the count keeps the fresh prior's wide rate from the servo); resume = its coasted state, updated by those frames (its innovation gate re-initialises it only if they fall outside the gate)
  coast: rate  # what the two-stage sensor commands once the fine camera has lost the spot and the coarse camera has no fix either (a blackout, or the spot outside the coarse field): rate = the tracker's set-point of that frame carried at its rate (rate memory, the coast of a tracking radar), since over seconds a constant rate predicts this path better than any tracker's model with an acceleration state (whose acceleration noise grows as t^2 and an identified jerk as t^3: aptrack.twostage) and a model's coast with no end runs away; model = the tracker coasts on its own model for as long as no camera sees the spot (the previous rule)
  blackout_s: null  # [start, end) in s with the beacon hidden from both cameras (a cloud, the airframe's shadow); null = none
  sweep_variants: [rls_pf, kalman]  # the trackers compared at every closed-loop sweep point: the paper's comparison (first: the denominator of the ratios)
  sweeps:  # the closed loop's sensitivity on the sweeps' runs (sweeps.runs, paired): each point overrides dotted config keys
    bandwidth:  # a slower servo low-pass filters every tracker's error (config/large.yaml adds 10 Hz)
      - {loop.bandwidth_hz: 2.0}  # a sluggish turntable
    startup:  # a longer software start-up: the initial stage the paper's lost lock comes from
      - {loop.startup_s: 1.0}
    # feed-forward off and the camera's own field of view: in config/large.yaml (time budget)

platforms:  # moving bases for loop.platform (aptrack.airborne): per gimbal axis, the base angle's spectrum, attitude wander plus vibration. Levels are assumed, of the order the airborne and spacecraft terminal literature reports, not a measured aircraft's: attitude wander of a few tenths of a degree under an autopilot in light turbulence; vibration of tens of urad rms concentrated below a few hundred Hz with narrow lines (Arnon & Kopeika 1997, Proc. IEEE 85(10) 1646, for terminal vibration spectra and their effect on the link; Wittig et al. 1990, Proc. SPIE 1218 205, the OLYMPUS measurements behind ESA's SILEX model; MIL-STD-810H Method 514.8 for aircraft vibration: broadband with engine and propeller lines)
  aircraft:  # a transport aircraft in cruise, light turbulence, autopilot holding attitude
    wander_mrad: 3.0  # rms attitude wander per axis, mrad (0.17 deg): a few tenths of a degree under an autopilot
    wander_tau_s: 2.0  # time constant of the wander (second-order Gauss-Markov, rate rms wander / tau = 1.5 mrad/s): the seconds an autopilot takes to correct a gust
    vibration_urad: 30.0  # broadband angular vibration rms per axis, urad: tens of urad, the order of the terminal vibration in the sources above
    vibration_band_hz: [5.0, 200.0]  # band of the broadband vibration, Hz: airframe modes upward, to where the mount's isolators and the servo's 1 kHz rate end it
    lines:  # narrow lines on the broadband part: frequency, rms and width (Gaussian std)
      - {f_hz: 12.0, urad: 40.0, width_hz: 0.5}  # a fuselage bending mode, the lowest structural modes of a transport aircraft sitting near 10 Hz
      - {f_hz: 60.0, urad: 20.0, width_hz: 1.0}  # an engine or propeller harmonic, blade-passing frequencies of tens of Hz

airborne:  # the terminal on the moving base: the closed loop's trackers with the platform still and moving, paired run by run with Tab. 1's closed loop (aptrack.airborne_study)
  runs: 4  # the first runs of Tab. 1's closed loop: the fewest that give an interval, the default's time budget (config/large.yaml runs 100)
  platform: aircraft  # the base of the study, a name of the platforms section
  stabilisation: [inertial, encoder]  # the gimbal on that base: a stabilised gimbal (rate gyro on the load), and the lab's encoder servo unchanged, whose tracker must follow the aircraft's attitude too (feedforward is in config/large.yaml)
  variants: [rls_pf, kalman, oracle]  # the paper's pair and the servo's floor (config/large.yaml runs every closed-loop variant); each needs its still runs in loop.variants
  divergence_mrad: 2.0  # the beam's 1/e^2 half-angle, mrad: a wide beacon-class beam matched to the 3 mrad lock zone, whose 3 dB radius (1.18 mrad) sits among the errors the trackers make; a communication beam of tens of urad needs a fine stage this loop does not have
  threshold_db: 3.0  # the fade counted as an outage, dB below the peak: half the power, the link margin link budgets commonly reserve for pointing
  sweeps: {}  # dotted overrides, each point rerunning the study (still and moving) at its settings: none by default (the time budget); config/large.yaml sweeps the vibration level and the servo bandwidth
  handover:  # the two-stage sensor's hand-over rule measured (aptrack.twostage): each case in each condition with the single camera and with the two-stage sensor, the same runs, noise and seeds (paired)
    runs: 4  # the first runs of Tab. 1's closed loop: the fewest that give an interval, the default's time budget (config/large.yaml runs 100)
    duration_s: 10.0  # the first seconds of the path: the acquisition and the blackout both fall in them, and a single camera that has lost the spot stays lost (it is charged the rest of this window); config/large.yaml runs the whole 120 s
    conditions: [still, encoder]  # the lab's still base, and the aircraft (airborne.platform) with the encoder servo, whose tracker must follow the aircraft's attitude too (config/large.yaml adds inertial)
    variants: [rls_pf, kalman, oracle]  # the paper's pair and the oracle (the true angle commanded once the fine camera holds the spot): each needs its entry in loop.variants
    handbacks: [reinit]  # the two-stage sensor run with each hand-back (loop.handback): the loop's own alone, the default's time budget (the every-tracker matrix below takes its place); config/large.yaml sets the resumed state beside it, paired, for what the choice changes
    cases:  # what the coarse camera is for, each a set of dotted loop overrides
      offset: {loop.initial_offset: 1.5e-2}  # 15 mrad per axis (21 mrad radial) of initial pointing error: outside the 5 mrad fine field, inside the 25 mrad coarse one, a terminal pointed open loop from navigation data
      blackout: {loop.blackout_s: [5.0, 6.0]}  # the beacon hidden from both cameras for 1 s once tracking has settled: a cloud, or the airframe's own shadow
  matrix:  # every tracker with the platform still and moving, with the fine camera alone and with the two-stage sensor (at loop.handback), on Tab. 1's own start, the same runs, noise and seeds (paired; aptrack.airborne_study.run_matrix)
    runs: 4  # the first runs of Tab. 1's closed loop: the fewest that give an interval, the default's time budget (config/large.yaml runs 100)
    duration_s: 6.0  # the first seconds of the path: the acquisition, where the two-stage sensor acts, and three time constants of the attitude wander after it; each closed-loop run costs the same per frame whatever the run count (the loop's frame is stepped from Python), so the window, not the runs, is the budget's lever (config/large.yaml runs the whole 120 s)
    conditions: [still, encoder]  # the lab's still base, and the aircraft (airborne.platform) with the encoder servo, as the hand-over study's: the mode in which the tracker, not a gyro, must follow the base's attitude, so the one where trackers can differ (the stabilised gimbal's line of sight moves by tens of urad; config/large.yaml adds every mode)
    variants: [rls_pf, rls_pf_fixed, rls_pf_plain, kalman, kalman_tuned, rls_kf, cv, singer, cs, imm, ghk, oracle]  # the paper's PF and its variants, the paper's Kalman and the tuned one, the identification in a Kalman filter, each baseline family at its rule-of-thumb setting, and the oracle (config/large.yaml adds the tuned baselines)

metrics:  # Tab. 1's indicators, which the paper names but does not define (definitions in aptrack.metrics)
  fov_mrad: 3.0  # the fine-tracking field of view, mrad: the paper's 3 mrad, taken as the error radius (lock while |error| <= fov), since the paper compares error margins with it directly
  hold_s: 1.0  # settled lock = the error stays in the band for this long; the response time is the start of the first settled lock: a second is long against the 20 ms frame and short against the paper's 3.6 s response
  settle_band: 1.0  # the settling band as a fraction of the FOV: settled means in lock and staying there for hold_s, so the response time is the time to a lock that holds, the one threshold the paper names (its 3 mrad); a narrower band would add a second, unstated threshold
  settle_bands: [0.5, 0.6667]  # further bands the closed loop's Tab. 1 is re-scored at, from the same tracks (aptrack.metric_choices): 2/3 FOV is the paper's 2 mrad (its errors are "generally less than 2 mrad"), 1/2 a stricter one; they show how far the response time, and the window the margin and RMSE are taken over, depend on the band
  rmse_from: lock  # RMSE (and error margin) over the tracking window, from the first settled lock on: the paper's 2.8 mrad margin is below the FOV though it lost lock for 1.5 s at the start
  tab1_axis: radial  # the error Tab. 1 reports: the radial (angular) separation, what decides lock in a circular FOV; per-axis values are in data/indicators.csv
  ci_level: 0.95  # confidence level of every interval
  ci_method: t  # Student t interval for means over runs (bootstrap is the alternative); ratios use a paired bootstrap
  n_boot: 2000  # bootstrap replicates for the ratio intervals
  ratios:  # paired ratios reported with CIs (numerator / denominator)
    - [kalman, rls_pf]  # the paper's comparison, Kalman / PF (Tab. 1's ratios computed from the printed values)
    - [kalman, rls_kf]  # what identification brings inside a Kalman filter
    - [rls_pf_fixed, rls_pf]  # what identification brings inside the PF
    - [rls_kf, rls_pf]  # what the particle filter brings given the same identification
    - [kalman_tuned, rls_pf]  # the comparison against the tuned-fair baseline

sweeps:  # sensitivity of the verdict to the choices most likely to change it; each point reruns rls_pf and kalman on the first runs of Tab. 1's noise (paired)
  runs: 30  # Monte Carlo runs per sweep point, the same realisations at every point
  variants: [rls_pf, kalman]  # the trackers compared at every point: the paper's comparison
  points:  # each sweep a list of points, each point overrides of dotted config keys
    default:  # the default config on the sweeps' runs: the common reference point
      - {}  # nothing overridden
    sampling_period:  # h: slower sampling raises the regression's signal against its noise
      - {frames.period_s: 0.01}  # 100 Hz
      - {frames.period_s: 0.05}  # 20 Hz
    sensor_noise:  # the sensor's noise, true and assumed alike
      - {measurement.meas_std_mrad: 0.05, trackers.meas_std: 5.0e-5}  # a quarter of the default
      - {measurement.meas_std_mrad: 0.8, trackers.meas_std: 8.0e-4}  # four times the default
    kalman_process_noise:  # the baseline's q alone, the PF unchanged
      - {variants.kalman.process_noise: 1.0e-7}  # 1000 times smaller: a sluggish Kalman
      - {variants.kalman.process_noise: 1.0e-1}  # 1000 times larger: a nervous Kalman
    # The PF's own knobs (its q, the forgetting, the identification's feed and estimator, the
    # state prior, the particle count) are swept in config/large.yaml: with them the default
    # build outgrows its time budget.

faults:  # measurement-fault scenarios: each sets measurement.faults (replacing it) and reruns the trackers below on the sweeps' runs, the same noise realisations as the no-fault reference (paired)
  variants:  # the trackers run under every fault: a name of the variants section ({} = as defined there, or overrides of it) or a new variant defined the same way
    rls_pf: {}  # the paper's method, as in Tab. 1
    rls_pf_robust: {method: rls_pf, likelihood: student_t}  # the paper's PF with the robust Student-t likelihood (trackers.likelihood_df degrees of freedom, scale meas_std): what a likelihood that expects outliers buys
    kalman: {}  # the paper's baseline, as in Tab. 1
    rls_kf: {}  # the identification driving a Kalman filter: a linear filter has no robust likelihood to turn to
    rls_pf_plain: {}  # the paper's PF without the gate, re-initiation and rescue: what they buy under each fault
    kalman_plain: {method: kalman, innovation_gate: null, reacquire_after: null}  # the Kalman baseline without the innovation gate: what the gate buys it
  ratios:  # paired ratios reported under every fault (numerator / denominator, as metrics.ratios)
    - [rls_pf, rls_pf_robust]  # what the robust likelihood buys the paper's PF (above 1: the robust PF is better)
    - [kalman, rls_pf]  # whether the paper's comparison survives the fault
    - [rls_pf_plain, rls_pf]  # what the innovation gate, re-initiation, collapse rescue and filled feed buy the paper's PF (above 1: they help)
  scenarios:  # name: the measurement.faults of the scenario
    none: {}  # the no-fault reference on the same runs: what each fault costs, and what the robust likelihood costs when nothing is wrong
    dropouts: {dropout: {fraction: 0.1}}  # 10% of frames lost at random (a missed centroid), the order of a camera with occasional failed spot detections
    blackout: {blackout: {start_s: 100.0, duration_s: 2.0}}  # 2 s with no measurement (the beam blocked), starting at 100 s, mid-way through the 6 deg/s clockwise circle (85-115 s), where coasting on a wrong model drifts fastest; the re-acquisition time is measured after it
    outliers: {outliers: {fraction: 0.01, sigma_multiple: 50.0}}  # 1% of frames a false centroid 50 sigma (10 mrad, three FOVs) away on each axis with random signs: a glint no Gaussian likelihood can explain
    student_t: {student_t: {df: 3.0, match: std}}  # Student-t sensor noise with 3 degrees of freedom (the fewest whole degrees with a finite variance: the heaviest such tails), matched to the Gaussian's std (not its scale parameter), so the noise power is unchanged and only its tails grow: the Kalman filters' assumed variance stays right and any loss is the tails'

trajectories:  # real motion as a ground terminal sees it (aptrack.trajectory.load: one entry per name, its source and that source's keys); each runs the real_motion trackers open loop with its own Tab. 1
  paper:  # the paper's path on the wall, the reference the real trajectories are read against
    source: wall  # eq. (14)-(15) from the scenario section above, angles bit for bit
  belevingsvlucht:  # an airliner's sightseeing flight over the Netherlands, recorded by ADS-B (the traffic package's featured sample)
    source: adsb  # recorded ADS-B fixes, fitted in the station's east-north-up frame and converted to angles
    sample: featured/belevingsvlucht  # the sample's path in the traffic package, without .json.gz
    station: [52.4603, 5.5272, -4.0]  # ground terminal at Lelystad airport (latitude deg, longitude deg, altitude m), the flight's base, so the aircraft passes near and far
    window_rule: {duration_s: 120, statistic: sky_accel_rms, select: largest, elevation_deg: [5, 60]}  # the paper's 120 s where the line of sight accelerates most (rms on the sky) among the gap-free windows whose elevation stays within 5-60 deg: above the usual 5 deg mask of a ground terminal (this flight, at a few hundred metres, is below 10 deg for most of the recording) and below 60 deg, where the azimuth gimbal's rate is at most twice the line of sight's (1/cos E <= 2): the hardest motion the flight offers, not the keyhole the satellite below tests
  aircraft_carrier:  # carrier aircraft circling off San Diego (the traffic package's military sample): a second aircraft, and the control case beside belevingsvlucht's hardest window
    source: adsb  # recorded ADS-B fixes, fitted in the station's east-north-up frame and converted to angles
    sample: military/aircraft_carrier  # the sample's path in the traffic package, without .json.gz
    station: [32.6991, -117.2153, 8.0]  # ground terminal at Naval Air Station North Island (latitude deg, longitude deg, altitude m), the aircraft's home field
    window_rule: {duration_s: 120, statistic: sky_accel_rms, select: smallest, elevation_deg: [5, 60]}  # the paper's 120 s where the line of sight accelerates least (rms on the sky) among the gap-free windows within belevingsvlucht's 5-60 deg band: real motion as gentle as the wall's, so that a tracker's failure on the hardest window is read against the same trackers on an easy one of real flight
  cbers2:  # a low-Earth-orbit satellite (CBERS 2, 28057 in sgp4's verification file) passing near the zenith
    source: tle  # propagated from its two-line elements by skyfield at the frame rate, geometric angles
    catalog: 28057  # CBERS 2's catalogue number in sgp4's shipped verification TLEs (no download)
    station: [-22.6847, -44.9845, 570.0]  # ground terminal at Cachoeira Paulista, Brazil (deg, deg, m), the CBERS ground station, under the satellite's track
    min_elevation_deg: 10  # the part of the pass above 10 deg, where a ground terminal's line of sight clears terrain and the thickest air
    pass: 0  # the first pass after the epoch rising through min_elevation_deg: near the zenith from this station, through the azimuth keyhole
    window_rule: {duration_s: 120, statistic: azimuth_rate_rms, select: largest}  # the paper's 120 s where the azimuth gimbal turns fastest (rms): the keyhole around the culmination, so that `make report` stays within minutes on two cores; config/large.yaml runs the whole pass

real_motion:  # the study of the trajectories above, open and closed loop
  runs: 30  # paired measurement-noise realisations per trajectory (measurement.meas_std_mrad), every tracker on the same ones: the fewest for a t interval near its normal limit; each trajectory draws its own from the seed and its name, so adding one changes no other
  untracked: [paper]  # trajectories sampled and measured (their statistics beside the others', the PF's cost on them) but run by no tracker: the paper's path, whose Tab. 1 in both loops is the pipeline's own on more runs (config/large.yaml tracks it here too); a name the trajectories section lacks is ignored, so a section of one's own needs no edit here
  variants: [rls_pf, kalman]  # the variants run open loop on every trajectory: the paper's two (config/large.yaml adds rls_kf, rls_pf_plain and rls_pf_fixed, which separate what the identification, the PF and its robustness steps do: the default's time budget goes to the closed loop below instead; the tuned Kalman is tuned on the paper's path, so it is left out)
  closed:  # every trajectory in the closed pointing loop too (aptrack.loop with the loop section's servo, camera, start-up and limits, as Tab. 1's closed loop runs the paper's path), the camera's noise that of the open loop's runs, run by run
    variants: [rls_pf, kalman, oracle]  # the paper's pair and the oracle (the true angle and rate commanded): the servo's own floor, what the gimbal's lag and limits cost on the motion whatever the tracker (config/large.yaml runs every real_motion variant)
    overrides: {}  # dotted loop.* keys for the trajectories' loop: none, so it is Tab. 1's loop (start-up hold, fine camera alone) and the two loops' results read side by side; {loop.sensor: two_stage} would add the coarse camera that re-acquires a target lost during the start-up hold
  interpolation:  # each ADS-B trajectory fitted again by the second method (the interpolating quintic beside the smoothing one), same fixes and window: the angles' difference and the trackers' RMSE on it, same noise
    runs: 10  # the first open-loop runs, paired: a ratio of two fits' RMSEs on the same noise varies far less than either RMSE, and the default's time budget holds no more (config/large.yaml runs all 30)
    variants: [rls_pf, kalman]  # every real_motion tracker of the default (each must be one: its open-loop tracks are the first fit's side)

identification:  # the identification study (aptrack.idstudy, one job): eq. (10)'s bias on a positive control, the identification's unbiased variants, and paths where the model of eq. (2) matters, each with its Tab. 1; sized for the default's time budget, config/large.yaml runs the full study
  runs: 4  # paired noise realisations per path (the sensor of measurement.meas_std_mrad, each path its own stream): the fewest with a t interval, the default's budget; config/large.yaml runs 100
  closed: true  # Tab. 1 on every path in the closed pointing loop too (the loop section's camera, servo and noise, paired with the open loop's runs), the oracle's floor beside it: the paper's Tab. 1 is a test bed's, and a tracker's lag and losses of lock become pointing errors only there
  prior_std: [2.0e-4, 0.15, 0.1]  # every tracker's hand-over prior on the study's paths (angle, rate, acceleration std; null = the trackers section's), twice the largest initial value of the study's paths as the trackers section's is sized for the paper's path: the angle as there; the rate 150 mrad/s, twice the fast path's 75 mrad/s at t = 0 (the trackers section's 50 mrad/s puts it at 1.5 std); the acceleration 100 mrad/s^2, twice the singer path's step of 50 mrad/s^2 at t = 0, which the trackers section's 10 mrad/s^2 puts at 5 std, where no particle starts and the joint particles' (a, b) learn from a transient their states cannot follow
  strides: [1, 5, 25, 50]  # selection steps M (frames) of the bias table and of the online identification's sweep: consecutive frames (the paper's reading), then 0.1, 0.5 and 1 s, where the ceiling 5/(16 M h) falls from 15.6 to 0.31 1/s
  stride_variants: [rls_kf_bc]  # the variants whose online identification is re-run at every selection step of strides on every path (the identification alone, fed by the measurements): the bias-compensated RLS, the reading that is unbiased at the 1 s step; config/large.yaml adds plain least squares and directional forgetting
  control:  # the positive control: eq. (2) with known (a, b), transients from random rate and acceleration, clean and noisy
    a: -0.5  # 1/s: Singer's a = -1/tau for tau = 2 s, a manoeuvre's decay of the order of the paper's segments
    b: 0.01  # rad/s^3: a jerk of 10 mrad/s^3, the order of the rls_prior_std's b
    duration_s: 60  # per run: 30 time constants, the transient and its settled tail
    lengths_s: [10, 30, 60]  # N: each run's first 10 s (the default model paths' length), 30 s and the whole 60 s, how the error falls with the samples
    noise_mrad: [0.2, 1.0]  # white noise std beside the clean data: the sensor's (measurement.meas_std_mrad) and five times it, how the bias grows with the noise
    runs: 20  # transients pooled and spread over: enough for the 5-95% band
  paths:  # name: a path of aptrack.modelpaths; the paper's own path and data elsewhere are unchanged. The default runs the two model paths, Singer's 25 s long for the 1 s selection step, the jerk's 10 s (the time budget); config/large.yaml adds the paper's path and the faster one and lengthens the jerk's
    singer: {kind: singer, duration_s: 25, segment_s: 12.5, tau_s: 2.0, accel_mrad_s2: 50}  # acceleration steps of 50 mrad/s^2 (three times the paper path's largest) decaying with tau = 2 s: eq. (2) with a = -0.5 1/s, b = 0, the model Singer's filter assumes; 12.5 s segments so that the largest selection step (1 s, rows spanning 5 s) has 7.5 s of rows inside each segment (375 rows, 7.5 steps of 1 s), more than the 5 s of rows that straddle its start, within the time budget (config/large.yaml's are 15 s)
    jerk: {kind: jerk, duration_s: 10, segment_s: 2.5, jerk_mrad_s3: 10}  # constant jerk of 10 mrad/s^3 switching sign every 2.5 s (acceleration a triangle of 25 mrad/s^2): eq. (2) with a = 0, b != 0, which no constant-acceleration model follows without lag; the short second path (the time budget): its segments test the selection steps up to 0.1 s, at 0.5 and 1 s every row straddles a join (config/large.yaml's jerk path has 15 s segments)
  variants:  # the trackers on every path: a name of the variants section ({} = as defined there) or a new variant; the default runs the paper's pair, Singer's and the current statistical model, the bias-compensated identification and the joint particles, config/large.yaml every variant
    kalman: {}  # the paper's baseline, constant acceleration
    singer: {}  # Singer's model with its default tau: the fixed (a, 0)
    cs: {}  # the current statistical model: an adaptive-mean baseline, the third classical manoeuvre model beside CA and Singer
    rls_pf: {}  # the paper's method as the release runs it (prior, guard, bounds, gate)
    rls_kf_bc: {method: rls_kf, identify_stride: 50, forgetting: 0.998, estimator: bias_compensated}  # rows on samples 1 s apart (the ceiling at 0.31 1/s) with the noise's moments removed: unbiased in expectation; a memory of 500 rows (10 s) spans the 5 s stencil twice
    known_singer_ab: {method: rls_kf, fixed_params: [-0.5, 0.0]}  # the Kalman filter told the singer path's true (a, b) = (-1/tau, 0), no identification: the most a perfect identification can give there over kalman (the same q and gate), the ceiling the identifying variants' verdicts are read against; on the other paths a fixed model with tau = 2 s
    joint_pf: {method: joint_pf, n_particles: 250}  # state and (a, b) in one particle filter (Liu and West's kernel): identification without a regression, so without its bias; a quarter of the PF's particles, for the default's time budget, which the singer path's 25 s (for the 1 s selection step) spends (config/large.yaml runs 2000)
  verdict:  # paired RMSE ratios [tracker without identification, tracker with it]: above 1, identification helps
    - [kalman, rls_kf_bc]  # bias compensation against the model it starts from
    - [singer, rls_kf_bc]  # against the fixed Singer model
    - [cs, rls_kf_bc]  # against the current statistical model
    - [kalman, rls_pf]  # the paper's own pair
    - [kalman, joint_pf]  # the joint particles against the model they start from

figures:
  dpi: 150  # resolution of the PNG figures (the SVGs are vector)
cost:  # the report's cost section (the cost job): the size of each timing
  steps: 1000  # frames per timed series: a per-step median over many frames, since one frame's time is timer noise at microseconds
  batch: 20  # runs filtered at once for the batched figure: the Monte Carlo path's batching
  trajectory_steps: 3000  # frames of each trajectory timed (60 s at 50 Hz), centred on its largest change of rate, where the PF resamples most
  trajectory_runs: 10  # runs of each trajectory timed, both axes: a batch as the pipeline runs it
