# Workflow configuration (validated against workflow/schemas/config.schema.yaml).
# Override on the command line, e.g.
#   snakemake --cores 2 --config profile=figures
#   snakemake --cores 2 --config 'sweeps={nu_factor: [0.5, 1, 2, 4], h_over_r: [0.1, 0.05, 0.025]}'
profile: quick            # resolution profile: params/profiles/<profile>.yaml (tiny, quick, figures, paper)
nu0: 1.0e+15              # unit of the viscosity sweep [cm^2/s]
sweeps:
  nu_factor: [1, 2, 4]            # Fig. 3: nu in units of nu0, at the reference H/r
  h_over_r: [0.1, 0.05, 0.025]    # Fig. 4: disc aspect ratio, at nu0
reference_h_over_r: 0.05  # the sweeps meet at (nu0, this H/r) = the reference run
reference: params/reference.yaml
runs: params/runs.yaml
