$schema: "https://json-schema.org/draft/2020-12/schema"
description: aptrack configuration (config/config.yaml). Non-finite numbers are rejected by aptrack.config before this schema is applied.
type: object
additionalProperties: false
required: [seed, scenario, measurement, figures]
$defs:
  positive:
    type: number
    exclusiveMinimum: 0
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
  scenario:
    type: object
    additionalProperties: false
    required: [h, duration_s, speed_m_s, heading_deg, start_m, join, geometry, segments]
    properties:
      h: {$ref: "#/$defs/positive", description: sampling period, s}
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
    required: [meas_std_mrad]
    properties:
      meas_std_mrad: {$ref: "#/$defs/positive"}
  figures:
    type: object
    additionalProperties: false
    required: [dpi]
    properties:
      dpi: {type: integer, minimum: 10, maximum: 1200}
