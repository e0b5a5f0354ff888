# The figures profile's gap group (params/profiles/figures.yaml, group gap): scheme mfm, 56,000 particles,
# bulk viscosity and XSPH off, individual steps, on the gap16k.yaml run (fixed Jupiter accreting): the input
# of the MFM row of lever 36 in docs/performance.md (benchmarks/side_by_side.py --input).
disc:
  mass: 0.01
  n_particles: 56000
  r_in: 1.0
  r_out: 10.0
  sigma_slope: 0.75
eos:
  h_over_r: 0.05
integrator:
  individual: true
name: gap56k_mfm
output:
  checkpoint_every: 10.0
  map_pixels: 256
  map_times: []
  profile_bins: 50
  profile_every: 1.0
  record_every: 0.1
  time_unit: orbits
planets:
- a: 5.2
  accretion: fixed
  accretion_radius: 0.5
  e: 0.0
  mass: 1.0
  orbit: fixed
scheme: mfm
setup: disc
sph:
  n_neighbours: 60
star_mass: 1.0
viscosity:
  bulk: false
  bulk_f: 0.5
  mg: false
  nu: 1000000000000000.0
  xsph: false
  xsph_x: 0.5
