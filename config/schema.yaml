$schema: "https://json-schema.org/draft/2020-12/schema"
description: aptrack configuration (config/config.yaml). Non-finite numbers are rejected by aptrack.config before this schema is applied. The trackers' part (method names, options) is config/trackers.schema.yaml, generated from the tracker registry by `python -m aptrack schema`.
type: object
additionalProperties: false
required: [seed, frames, scenario, measurement, trackers, tuning, monte_carlo, variants, loop, metrics, sweeps, faults, figures, cost]
# trajectories and real_motion are optional: a config without them runs the paper's experiment only
$defs:
  pair:
    type: array
    items: {type: number}
    minItems: 2
    maxItems: 2
  positive:
    type: number
    exclusiveMinimum: 0
  fraction:
    type: number
    minimum: 0
    exclusiveMaximum: 1
  faults:
    description: measurement faults (aptrack.measure); an empty mapping is no fault
    type: object
    additionalProperties: false
    properties:
      dropout:
        type: object
        additionalProperties: false
        required: [fraction]
        properties:
          fraction: {$ref: "#/$defs/fraction"}
      blackout:
        type: object
        additionalProperties: false
        required: [start_s, duration_s]
        properties:
          start_s: {type: number, minimum: 0}
          duration_s: {$ref: "#/$defs/positive"}
      outliers:
        type: object
        additionalProperties: false
        required: [fraction, sigma_multiple]
        properties:
          fraction: {$ref: "#/$defs/fraction"}
          sigma_multiple: {type: number, minimum: 0}
      student_t:
        type: object
        additionalProperties: false
        required: [df, match]
        properties:
          df: {$ref: "#/$defs/positive"}
          match: {enum: [std, scale]}
  station:
    description: "[latitude deg, longitude deg, altitude m] of the ground terminal"
    type: array
    prefixItems: [{type: number, minimum: -90, maximum: 90}, {type: number, minimum: -180, maximum: 360}, {type: number}]
    minItems: 3
    maxItems: 3
  window:
    description: "[start s from the first fix, duration s]"
    type: array
    prefixItems: [{type: number, minimum: 0}, {type: number, exclusiveMinimum: 0}]
    minItems: 2
    maxItems: 2
  window_rule:
    description: a window chosen by a stated rule (aptrack.trajectory.window_rule); null = none
    oneOf:
      - {type: "null"}
      - type: object
        additionalProperties: false
        required: [duration_s]
        properties:
          duration_s: {$ref: "#/$defs/positive"}
          statistic: {enum: [sky_accel_rms, sky_accel_max, sky_rate_rms, sky_rate_max, azimuth_rate_rms, azimuth_rate_max]}
          select: {enum: [largest, smallest]}
          elevation_deg:
            type: array
            prefixItems: [{type: number, minimum: -90, maximum: 90}, {type: number, minimum: -90, maximum: 90}]
            minItems: 2
            maxItems: 2
          step_s: {$ref: "#/$defs/positive"}
  trajectory:
    description: one entry of the trajectories section (aptrack.trajectory.load); what needs the data (a window inside the recording, a pass that exists) is checked when the trajectory is loaded
    type: object
    required: [source]
    properties:
      source: {enum: [wall, adsb, tle, csv]}
    allOf:
      - if: {properties: {source: {const: wall}}}
        then:
          additionalProperties: false
          properties:
            source: {}
            scenario: {type: object}
      - if: {properties: {source: {const: adsb}}}
        then:
          additionalProperties: false
          required: [sample, station]
          properties:
            source: {}
            sample: {type: string, minLength: 1}
            flight: {type: [string, integer]}
            station: {$ref: "#/$defs/station"}
            window_s: {$ref: "#/$defs/window"}
            window_rule: {$ref: "#/$defs/window_rule"}
            interpolation: {enum: [quintic_smoothing, quintic_interp]}
            residual_m:
              oneOf:
                - {$ref: "#/$defs/positive"}
                - {type: array, items: {$ref: "#/$defs/positive"}, minItems: 3, maxItems: 3}
            max_gap_s: {$ref: "#/$defs/positive"}
            outlier_m: {$ref: "#/$defs/positive"}
      - if: {properties: {source: {const: tle}}}
        then:
          additionalProperties: false
          required: [station]
          properties:
            source: {}
            catalog: {type: integer, minimum: 1}
            lines:
              oneOf:
                - {type: string}
                - {type: array, items: {type: string}, minItems: 2, maxItems: 2}
            station: {$ref: "#/$defs/station"}
            min_elevation_deg: {type: number, minimum: -90, maximum: 90}
            pass:
              oneOf:
                - {type: integer, minimum: 0}
                - {const: highest}
            search_days: {$ref: "#/$defs/positive"}
            window_s:
              oneOf:
                - {type: "null"}
                - {$ref: "#/$defs/window"}
            window_rule: {$ref: "#/$defs/window_rule"}
      - if: {properties: {source: {const: csv}}}
        then:
          additionalProperties: false
          required: [path]
          properties:
            source: {}
            path: {type: string, minLength: 1}
            station: {$ref: "#/$defs/station"}
            window_s: {$ref: "#/$defs/window"}
            window_rule: {$ref: "#/$defs/window_rule"}
            interpolation: {enum: [quintic_smoothing, quintic_interp]}
            residual_m:
              oneOf:
                - {$ref: "#/$defs/positive"}
                - {type: array, items: {$ref: "#/$defs/positive"}, minItems: 3, maxItems: 3}
            max_gap_s: {$ref: "#/$defs/positive"}
            outlier_m: {$ref: "#/$defs/positive"}
  segment:
    type: object
    required: [kind, duration_s]
    properties:
      kind:
        enum: [circle, line, accel]
      duration_s: {$ref: "#/$defs/positive"}
      turn_rate_deg_s: {type: number}
      accel_m_s2: {type: number}
    allOf:
      - if: {properties: {kind: {const: circle}}}
        then:
          required: [turn_rate_deg_s]
          properties:
            kind: {}
            duration_s: {}
            turn_rate_deg_s: {not: {const: 0}}
          additionalProperties: false
      - if: {properties: {kind: {const: line}}}
        then:
          properties:
            kind: {}
            duration_s: {}
          additionalProperties: false
      - if: {properties: {kind: {const: accel}}}
        then:
          required: [accel_m_s2]
          properties:
            kind: {}
            duration_s: {}
            accel_m_s2: {}
          additionalProperties: false
properties:
  seed:
    description: root entropy of every random stream
    type: integer
    minimum: 0
  frames:
    description: the fine camera's frames, the clock of every stage
    type: object
    additionalProperties: false
    required: [period_s]
    properties:
      period_s: {$ref: "#/$defs/positive", description: frame period h, s}
  scenario:
    description: the paper's wall path, sampled at frames.period_s
    type: object
    additionalProperties: false
    required: [duration_s, speed_m_s, heading_deg, start_m, join, geometry, segments]
    properties:
      duration_s: {$ref: "#/$defs/positive"}
      speed_m_s: {$ref: "#/$defs/positive"}
      heading_deg: {type: number}
      start_m:
        type: array
        items: {type: number}
        minItems: 2
        maxItems: 2
      join:
        enum: [continuous]
      geometry:
        type: object
        additionalProperties: false
        required: [L_m, Z1_m]
        properties:
          L_m: {$ref: "#/$defs/positive"}
          Z1_m: {type: number}
      segments:
        type: array
        minItems: 1
        items: {$ref: "#/$defs/segment"}
  measurement:
    type: object
    additionalProperties: false
    required: [meas_std_mrad, faults]
    properties:
      meas_std_mrad: {$ref: "#/$defs/positive"}
      faults: {$ref: "#/$defs/faults"}
  trackers:
    $ref: "trackers.schema.yaml#/$defs/trackers_section"
  tuning:
    type: object
    additionalProperties: false
    required: [runs, grids]
    properties:
      runs: {type: integer, minimum: 1, maximum: 10000}
      grids:
        type: object
        additionalProperties:
          type: object
          minProperties: 1
          additionalProperties:
            type: array
            minItems: 1
            items: {type: number}
  baselines:
    description: the baselines' parameter sweep (aptrack.baselines); optional
    type: object
    additionalProperties: false
    required: [runs, sweeps]
    properties:
      runs: {type: integer, minimum: 2, maximum: 100000}
      sweeps:
        type: object
        additionalProperties:
          type: object
          additionalProperties: false
          required: [variant, grid]
          properties:
            variant: {type: string}
            grid:
              type: object
              minProperties: 1
              additionalProperties:
                type: array
                minItems: 1
                items: {type: number}
  monte_carlo:
    type: object
    additionalProperties: false
    required: [runs]
    properties:
      runs: {type: integer, minimum: 1, maximum: 100000}
  variants:
    type: object
    minProperties: 1
    propertyNames: {pattern: "^[A-Za-z][A-Za-z0-9_]*$"}
    additionalProperties:
      $ref: "trackers.schema.yaml#/$defs/tracker_params"
      required: [method]
      properties:
        method: {$ref: "trackers.schema.yaml#/$defs/method"}
      unevaluatedProperties: false
  loop:
    type: object
    additionalProperties: false
    required: [mode, variants, sweep_variants, sweeps, bandwidth_hz, damping, time_constant_s, servo_rate_hz, feedforward, latency_frames, latency_compensation, fov_camera, startup_s, initial_offset, rate_limit, accel_limit]
    properties:
      mode: {enum: [open, closed]}
      variants:
        type: array
        minItems: 1
        items: {type: string}
      sweep_variants:
        type: array
        minItems: 2
        items: {type: string}
      sweeps:
        type: object
        propertyNames: {pattern: "^[A-Za-z][A-Za-z0-9_]*$"}
        additionalProperties:
          type: array
          minItems: 1
          items:
            type: object
            propertyNames: {pattern: "^[A-Za-z_][A-Za-z0-9_.]*$"}
      bandwidth_hz: {$ref: "#/$defs/positive"}
      damping: {$ref: "#/$defs/positive"}
      time_constant_s: {$ref: "#/$defs/positive"}
      servo_rate_hz: {$ref: "#/$defs/positive"}
      feedforward: {type: boolean}
      latency_frames: {type: integer, minimum: 0, maximum: 1000}
      latency_compensation: {type: boolean}
      fov_camera: {$ref: "#/$defs/positive"}
      startup_s: {type: number, minimum: 0}
      initial_offset: {type: number}
      rate_limit:
        oneOf:
          - {type: "null"}
          - {$ref: "#/$defs/positive"}
      accel_limit:
        oneOf:
          - {type: "null"}
          - {$ref: "#/$defs/positive"}
      platform:
        oneOf:
          - {type: "null"}
          - {type: string}
      stabilisation: {enum: [inertial, feedforward, encoder]}
      base_rate_bandwidth_hz: {$ref: "#/$defs/positive"}
      sensor: {enum: [single, two_stage]}
      coarse_fov: {$ref: "#/$defs/positive"}
      coarse_meas_std: {$ref: "#/$defs/positive"}
      coarse_rate_hz: {$ref: "#/$defs/positive"}
      coarse_latency_frames: {type: integer, minimum: 0, maximum: 1000}
      coarse_process_noise: {$ref: "#/$defs/positive"}
      lose_frames: {type: integer, minimum: 1, maximum: 100000}
      regain_frames: {type: integer, minimum: 1, maximum: 100000}
      handback: {enum: [reinit, resume]}
      coast: {enum: [rate, model]}
      blackout_s:
        oneOf:
          - {type: "null"}
          - {type: array, items: {type: number, minimum: 0}, minItems: 2, maxItems: 2}
  platforms:
    type: object
    required: [aircraft]
    propertyNames: {pattern: "^[A-Za-z][A-Za-z0-9_]*$"}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [wander_mrad, wander_tau_s, vibration_urad, vibration_band_hz, lines]
      properties:
        wander_mrad: {type: number, minimum: 0}
        wander_tau_s: {$ref: "#/$defs/positive"}
        vibration_urad: {type: number, minimum: 0}
        vibration_band_hz:
          type: array
          items: {type: number, minimum: 0}
          minItems: 2
          maxItems: 2
        lines:
          type: array
          items:
            type: object
            additionalProperties: false
            required: [f_hz, urad, width_hz]
            properties:
              f_hz: {$ref: "#/$defs/positive"}
              urad: {$ref: "#/$defs/positive"}
              width_hz: {$ref: "#/$defs/positive"}
  airborne:
    type: object
    additionalProperties: false
    required: [runs, platform, stabilisation, variants, divergence_mrad, threshold_db, sweeps]
    properties:
      runs: {type: integer, minimum: 2, maximum: 100000}
      platform: {type: string}
      stabilisation:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [inertial, feedforward, encoder]}
      variants:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: string}
      divergence_mrad: {$ref: "#/$defs/positive"}
      threshold_db: {$ref: "#/$defs/positive"}
      handover:
        type: object
        additionalProperties: false
        required: [runs, duration_s, conditions, variants, cases]
        properties:
          runs: {type: integer, minimum: 2, maximum: 100000}
          duration_s: {$ref: "#/$defs/positive"}
          conditions:
            type: array
            minItems: 1
            uniqueItems: true
            items: {enum: [still, inertial, feedforward, encoder]}
          handbacks:
            type: array
            minItems: 1
            uniqueItems: true
            items: {enum: [reinit, resume]}
          variants:
            type: array
            minItems: 1
            uniqueItems: true
            items: {type: string}
          cases:
            type: object
            minProperties: 1
            propertyNames: {pattern: "^[A-Za-z][A-Za-z0-9_]*$"}
            additionalProperties:
              type: object
              propertyNames: {pattern: "^[A-Za-z_][A-Za-z0-9_.]*$"}
      matrix:
        type: object
        additionalProperties: false
        required: [runs, duration_s, conditions, variants]
        properties:
          runs: {type: integer, minimum: 2, maximum: 100000}
          duration_s: {$ref: "#/$defs/positive"}
          conditions:
            type: array
            minItems: 1
            uniqueItems: true
            items: {enum: [still, inertial, feedforward, encoder]}
          variants:
            type: array
            minItems: 1
            uniqueItems: true
            items: {type: string}
      sweeps:
        type: object
        propertyNames: {pattern: "^[A-Za-z][A-Za-z0-9_]*$"}
        additionalProperties:
          type: array
          minItems: 1
          items:
            type: object
            propertyNames: {pattern: "^[A-Za-z_][A-Za-z0-9_.]*$"}
  metrics:
    type: object
    additionalProperties: false
    required: [fov_mrad, hold_s, settle_band, rmse_from, tab1_axis, ci_level, ci_method, n_boot, ratios]
    properties:
      fov_mrad: {$ref: "#/$defs/positive"}
      hold_s: {type: number, minimum: 0}
      settle_band: {type: number, exclusiveMinimum: 0, maximum: 1}
      settle_bands:
        type: array
        items: {type: number, exclusiveMinimum: 0, maximum: 1}
      rmse_from: {enum: [lock, start]}
      tab1_axis: {enum: [azimuth, elevation, radial]}
      ci_level: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
      ci_method: {enum: [t, bootstrap]}
      n_boot: {type: integer, minimum: 100, maximum: 1000000}
      ratios:
        type: array
        items:
          type: array
          items: {type: string}
          minItems: 2
          maxItems: 2
  sweeps:
    type: object
    additionalProperties: false
    required: [runs, variants, points]
    properties:
      runs: {type: integer, minimum: 2, maximum: 100000}
      variants:
        type: array
        minItems: 2
        items: {type: string}
      points:
        type: object
        propertyNames: {pattern: "^[A-Za-z][A-Za-z0-9_]*$"}
        additionalProperties:
          type: array
          minItems: 1
          items:
            type: object
            propertyNames: {pattern: "^[A-Za-z_][A-Za-z0-9_.]*$"}
  faults:
    type: object
    additionalProperties: false
    required: [variants, ratios, scenarios]
    properties:
      variants:
        type: object
        minProperties: 1
        propertyNames: {pattern: "^[A-Za-z][A-Za-z0-9_]*$"}
        additionalProperties:
          $ref: "trackers.schema.yaml#/$defs/tracker_params"
          properties:
            method: {$ref: "trackers.schema.yaml#/$defs/method"}
          unevaluatedProperties: false
      ratios:
        type: array
        items:
          type: array
          items: {type: string}
          minItems: 2
          maxItems: 2
      scenarios:
        type: object
        minProperties: 1
        propertyNames: {pattern: "^[A-Za-z][A-Za-z0-9_]*$"}
        additionalProperties: {$ref: "#/$defs/faults"}
  trajectories:
    description: named trajectories (aptrack.trajectory.load), each run open loop by every real_motion variant
    type: object
    propertyNames: {pattern: "^[A-Za-z][A-Za-z0-9_]*$"}
    additionalProperties: {$ref: "#/$defs/trajectory"}
  real_motion:
    type: object
    additionalProperties: false
    required: [runs, variants]
    properties:
      runs: {type: integer, minimum: 2, maximum: 100000}
      untracked: {type: array, uniqueItems: true, items: {type: string}}
      variants:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: string}
      closed:
        description: the trajectories in the closed loop (absent or no variants = none)
        type: object
        additionalProperties: false
        properties:
          variants: {type: array, uniqueItems: true, items: {type: string}}
          overrides: {type: object}
      interpolation:
        description: the ADS-B trajectories' fit against the second interpolation (absent = none)
        type: object
        additionalProperties: false
        required: [runs, variants]
        properties:
          runs: {type: integer, minimum: 2, maximum: 100000}
          variants: {type: array, uniqueItems: true, items: {type: string}}
  identification:
    description: the identification study (aptrack.idstudy), optional; one job
    type: object
    additionalProperties: false
    required: [runs, closed, prior_std, strides, control, paths, variants, verdict]
    properties:
      runs: {type: integer, minimum: 2, maximum: 100000}
      closed: {type: boolean}
      prior_std:
        oneOf:
          - {type: "null"}
          - {type: array, minItems: 3, maxItems: 3, items: {$ref: "#/$defs/positive"}}
      strides:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: integer, minimum: 1, maximum: 1000}
      stride_variants:
        type: array
        uniqueItems: true
        items: {type: string}
      control:
        type: object
        additionalProperties: false
        required: [a, b, duration_s, runs, lengths_s, noise_mrad]
        properties:
          a: {type: number, maximum: 0}
          b: {type: number}
          duration_s: {$ref: "#/$defs/positive"}
          runs: {type: integer, minimum: 1, maximum: 100000}
          lengths_s:
            type: array
            minItems: 1
            uniqueItems: true
            items: {$ref: "#/$defs/positive"}
          noise_mrad:
            type: array
            minItems: 1
            uniqueItems: true
            items: {$ref: "#/$defs/positive"}
      paths:
        type: object
        minProperties: 1
        propertyNames: {pattern: "^[A-Za-z][A-Za-z0-9_]*$"}
        additionalProperties:
          type: object
          required: [kind]
          properties:
            kind: {enum: [wall, singer, jerk]}
          oneOf:
            - additionalProperties: false
              required: [window_s, rate_scale]
              properties:
                kind: {const: wall}
                window_s: {$ref: "#/$defs/window"}
                rate_scale: {$ref: "#/$defs/positive"}
            - additionalProperties: false
              required: [duration_s, segment_s, tau_s, accel_mrad_s2]
              properties:
                kind: {const: singer}
                duration_s: {$ref: "#/$defs/positive"}
                segment_s: {$ref: "#/$defs/positive"}
                tau_s: {$ref: "#/$defs/positive"}
                accel_mrad_s2: {type: number}
            - additionalProperties: false
              required: [duration_s, segment_s, jerk_mrad_s3]
              properties:
                kind: {const: jerk}
                duration_s: {$ref: "#/$defs/positive"}
                segment_s: {$ref: "#/$defs/positive"}
                jerk_mrad_s3: {type: number}
      variants:
        type: object
        minProperties: 1
        propertyNames: {pattern: "^[A-Za-z][A-Za-z0-9_]*$"}
        additionalProperties:
          $ref: "trackers.schema.yaml#/$defs/tracker_params"
          properties:
            method: {$ref: "trackers.schema.yaml#/$defs/method"}
          unevaluatedProperties: false
      verdict:
        type: array
        items:
          type: array
          items: {type: string}
          minItems: 2
          maxItems: 2
  figures:
    type: object
    additionalProperties: false
    required: [dpi]
    properties:
      dpi: {type: integer, minimum: 10, maximum: 1200}
  cost:
    description: the report's cost section (the cost job, aptrack.speed)
    type: object
    additionalProperties: false
    required: [steps, batch, trajectory_steps, trajectory_runs]
    properties:
      steps: {type: integer, minimum: 20}
      batch: {type: integer, minimum: 1}
      trajectory_steps: {type: integer, minimum: 20}
      trajectory_runs: {type: integer, minimum: 1}
