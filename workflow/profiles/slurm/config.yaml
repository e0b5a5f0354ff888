# Workflow profile: run the workflow through SLURM with
# snakemake-executor-plugin-slurm (pip install -e '.[slurm]').
#
#   snakemake --workflow-profile workflow/profiles/slurm [--config profile=tiny]
#
# Every rule that is not a local rule becomes one sbatch job: warm_numba, gap, ring,
# relax, release. collect, fig*, summary and all are local rules (`localrule: True` in
# workflow/rules/*.smk and the Snakefile): they run in the snakemake process (seconds each), so
# run snakemake where it may use a core (login node, screen/tmux, or a small sbatch job of its
# own).
# cpus_per_task is taken from the rule's `threads:` by the plugin
# (sbatch --cpus-per-task=<threads>; the job sees SLURM_CPUS_PER_TASK), so the
# numba thread count should come from {threads} in the rule.
#
# On a real cluster copy this directory and edit:
#   slurm_partition  the partition (queue) name of your site
#   slurm_account    uncomment and set if your site needs -A <account>
#   runtime          wall-clock minutes; set per rule below (set-resources)
#   mem_mb           memory per job in MB
# The defaults here match the one-node test cluster of cluster/start_slurm.sh
# (partition `debug`, 2 CPUs).
executor: slurm
jobs: 8
latency-wait: 30
rerun-incomplete: true
printshellcmds: true
default-resources:
  slurm_partition: debug
  # slurm_account: my_account
  runtime: 30
  mem_mb: 1000
# Per-rule runtime (minutes) and memory (MB). A --workflow-profile replaces
# workflow/profiles/default, so these mirror its set-resources: keep them in
# sync when rules change.
set-resources:
  warm_numba: {mem_mb: 1000, runtime: 10}
  gap: {mem_mb: 2000, runtime: 600}
  ring: {mem_mb: 1000, runtime: 120}
  relax: {mem_mb: 2000, runtime: 600}
  release: {mem_mb: 2000, runtime: 1440}
  collect: {mem_mb: 1000, runtime: 10}   # a local rule: applies only without its `localrule: True`
# First status check after this many seconds (plugin default 40; later checks
# back off by +10 s up to 180 s while no job finishes).
slurm-init-seconds-before-status-checks: 10
# Job status through squeue, not the plugin's default sacct: plugin 2.8.0
# does not recognise sacct's state "CANCELLED by <uid>" (what sacct prints for
# a job killed with scancel) and waits for such a job forever; squeue prints
# plain "CANCELLED".  squeue needs MinJobAge in slurm.conf well above the
# status check interval (the test cluster uses 3600 s; the slurm default 300 s
# also passes the plugin's check).  On a cluster with a small MinJobAge set
# this to sacct (or delete it) and do not scancel jobs by hand.
slurm-status-command: squeue
