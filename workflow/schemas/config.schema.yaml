$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  Workflow configuration (params/study.yaml, overridable with --config). Unknown keys and bad
  values stop the workflow before any job runs, with the key named.
type: object
additionalProperties: false
properties:
  profile:
    type: string
    enum: [tiny, quick, figures, paper]
    description: resolution profile, params/profiles/<profile>.yaml
  nu0:
    type: number
    exclusiveMinimum: 0
    description: unit of the viscosity sweep [cm^2/s]
  sweeps:
    type: object
    additionalProperties: false
    properties:
      nu_factor:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: number, exclusiveMinimum: 0}
        description: viscosities of Fig. 3 in units of nu0
      h_over_r:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: number, exclusiveMinimum: 0, maximum: 0.5}
        description: aspect ratios H/r of Fig. 4
    required: [nu_factor, h_over_r]
  reference_h_over_r:
    type: number
    exclusiveMinimum: 0
    maximum: 0.5
  reference: {type: string}
  runs: {type: string}
required: [profile, nu0, sweeps, reference_h_over_r, reference, runs]
