"""Meshless finite-mass (MFM) Godunov hydrodynamics (Hopkins 2015, MNRAS 450, 53; GIZMO).

A second scheme family beside the SPH pair passes of `sphcore/sph/`, selected by
`mfm.enabled` (preset `scheme: mfm`) in `derivs.evaluate`:

- density: the SPH summation density of `sph/passes.leaf_density` (the particle masses are
  fixed: MFM has no mass flux);
- `passes.mfm_gradient`: number density omega_i, the inverse moment matrix of the effective
  faces and the least-squares (matrix) gradients of Sigma and v with their slope limiters;
- `passes.mfm_force`: the momentum fluxes through the effective faces A_ij, the pressure of an
  exact isothermal Riemann solver at the face moving with the contact (`riemann`), plus the
  Navier-Stokes shear stress of the constant nu through the same faces;
- `single`: the two passes with float32 operands (`mfm.pair_precision: float32`: each pair in
  float32, float64 row sums of float32 run sums, the per-row work and the outputs float64);
- `hydro.mfm_hydro`: the two passes and the per-particle stress, as `derivs.evaluate` calls them.

The formulas and references are in docs/physics.md ("Meshless finite mass").
"""
