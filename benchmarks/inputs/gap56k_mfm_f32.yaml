# gap56k_mfm.yaml with the float32 MFM pair passes (mfm.pair_precision: float32): the second tree's input of
# lever 39 in docs/performance.md (benchmarks/side_by_side.py --input gap56k_mfm.yaml --input-b this file).
# float32 is now the default, so on the current tree the two inputs are the same run; this one asks an
# older tree for the float32 passes.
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
mfm:
  pair_precision: float32
name: gap56k_mfm_f32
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
