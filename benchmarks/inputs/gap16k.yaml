# The figures profile's gap run on the default scheme before the gap group moved to MFM (gap_nu1_h0.05_xsph,
# 16,000 particles, accreting fixed Jupiter, individual steps): the input of the 100-orbit cost row of docs/performance.md.
disc:
  mass: 0.01
  n_particles: 16000
  r_in: 1.0
  r_out: 10.0
  sigma_slope: 0.75
eos:
  h_over_r: 0.05
integrator:
  individual: true
name: gap16k_default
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
setup: disc
sph:
  n_neighbours: 60
star_mass: 1.0
viscosity:
  bulk: true
  bulk_f: 0.5
  mg: false
  nu: 1000000000000000.0
  xsph: true
  xsph_x: 0.5
