# The paper's reference model (Sect. 3-4.1, docs/physics.md, section "Model"), in the physical units
# of the sphcore parameter schema (`python -m sphcore params` lists every field):
# 1 Mjup planet at 5.2 AU on a fixed circular orbit that accretes without growing, disc 1-10 AU,
# 0.01 Msun, Sigma ~ r^-3/4, ~3e5 particles, H/r = 0.05, nu = nu0 = 1e15 cm^2/s,
# 100 neighbours, bulk viscosity f = 0.5, XSPH x = 0.5.
# Every run of the study is this model plus the changes in params/runs.yaml, then the
# resolution profile's changes (params/profiles/<profile>.yaml) on top.
# The method: the project's default `scheme: quiet` (the paper's terms plus the reconstructed-jump
# viscosity, damping zones at the disc edges, an equilibrium start and held annuli beyond the open
# boundaries; docs/stability.md). For
# the paper's exact method set `scheme: paper` here (the viscous-ring runs of the appendix do).
name: reference
setup: disc
star_mass: 1.0
disc:
  r_in: 1.0
  r_out: 10.0
  mass: 0.01
  sigma_slope: 0.75
  n_particles: 300000
eos:
  h_over_r: 0.05
viscosity:
  nu: 1.0e+15
  bulk: true
  bulk_f: 0.5
  xsph: true
  xsph_x: 0.5
  mg: false
sph:
  n_neighbours: 100
planets:
  - {mass: 1.0, a: 5.2, e: 0.0, orbit: fixed, accretion: fixed, accretion_radius: 0.5}
output:
  time_unit: orbits
