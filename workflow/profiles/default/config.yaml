# Default workflow profile (used automatically by `snakemake` in this repository).
# Resources live here, not in the rules; the SLURM profile (workflow/profiles/slurm) has its own.
cores: 2
printshellcmds: false
rerun-incomplete: true
keep-going: false
latency-wait: 5
default-resources:
  mem_mb: 1000
  runtime: 30
set-resources:
  warm_numba: {mem_mb: 1000, runtime: 10}
  gap: {mem_mb: 2000, runtime: 600}
  ring: {mem_mb: 1000, runtime: 120}
  relax: {mem_mb: 2000, runtime: 600}
  release: {mem_mb: 2000, runtime: 1440}
  collect: {mem_mb: 1000, runtime: 10}
