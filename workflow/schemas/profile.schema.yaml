$schema: "https://json-schema.org/draft/2020-12/schema"
description: A resolution profile, params/profiles/<name>.yaml.
type: object
additionalProperties: false
definitions:
  group:
    type: object
    additionalProperties: false
    properties:
      until: {type: number, exclusiveMinimum: 0, description: "simulated time, in the run's output.time_unit"}
      profile_times: {type: array, items: {type: number, minimum: 0}}
      map_time: {type: number, minimum: 0}
      set: {type: object, description: "changes to the run parameters (sphcore schema, physical units)"}
    required: [until, set]
properties:
  description: {type: string}
  threads: {type: integer, minimum: 1}
  groups:
    type: object
    additionalProperties: false
    properties:
      gap: {$ref: "#/definitions/group"}
      migration_relax: {$ref: "#/definitions/group"}
      migration: {$ref: "#/definitions/group"}
      two_planets_relax: {$ref: "#/definitions/group"}
      two_planets: {$ref: "#/definitions/group"}
      ring: {$ref: "#/definitions/group"}
      xsph:
        $ref: "#/definitions/group"
        description: "optional: Fig. A.4's pair (the reference model with and without XSPH) in its own group,
          for a profile whose gap group runs a scheme without XSPH (mfm); without it the pair is the
          reference gap run and its _noxsph twin in the gap group"
    required: [gap, migration_relax, migration, two_planets_relax, two_planets, ring]
required: [description, threads, groups]
