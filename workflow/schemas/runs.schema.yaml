$schema: "https://json-schema.org/draft/2020-12/schema"
description: Run definitions, params/runs.yaml.
type: object
additionalProperties: false
properties:
  runs:
    type: object
    additionalProperties:
      type: object
      additionalProperties: false
      properties:
        group: {type: string, enum: [gap, migration_relax, migration, two_planets_relax, two_planets, ring]}
        init_from: {type: string}
        set: {type: object}
      required: [group, set]
required: [runs]
