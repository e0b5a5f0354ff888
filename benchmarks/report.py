"""Markdown tables of results/benchmarks/*.csv (the tables quoted in docs/performance.md).

    python benchmarks/report.py
"""
import csv
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _util  # noqa: E402


def _rows(name):
    path = _util.OUT / name
    if not path.exists():
        return []
    out = []
    for r in csv.DictReader(open(path)):
        for k, v in r.items():
            try:
                r[k] = int(v) if v.isdigit() else float(v)
            except (ValueError, AttributeError):
                pass
        out.append(r)
    return out


def table(rows, cols, heads=None):
    heads = heads or cols
    lines = ["| " + " | ".join(heads) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        cells = []
        for c in cols:
            v = r.get(c, "")
            if isinstance(v, float):
                v = f"{v:.3g}" if abs(v) < 1e4 else f"{v:.2e}"
            cells.append(str(v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main():
    b = _rows("step_vs_baseline.csv")
    if b:
        print("## step vs baseline\n")
        for r in b:
            r["now_rate_cpu"] = r["n"] / (1e-3 * r["cpu_ms_step_now"])
            r["base_rate_cpu"] = r["n"] / (1e-3 * r["cpu_ms_step_baseline"])
        print(table(b, ["threads", "load", "wall_ms_step_now", "wall_ms_step_baseline", "wall_speedup",
                        "cpu_ms_step_now", "cpu_ms_step_baseline", "cpu_speedup", "now_rate_cpu", "base_rate_cpu"],
                    ["threads", "load", "now ms (wall)", "baseline ms (wall)", "speed-up (wall)", "now ms (CPU)",
                     "baseline ms (CPU)", "speed-up (CPU)", "now particle-steps/s/core (CPU)",
                     "baseline particle-steps/s/core (CPU)"]))
    s = _rows("step.csv")
    if s:
        print("\n## passes\n")
        one = [r for r in s if r["threads"] == 1]
        passes = ["reorder", "leaf_candidates", "leaf_neighbours", "leaf_density", "leaf_gradient", "shear_tensor",
                  "leaf_force",
                  "gas_accel_from_bodies", "particle_timesteps", "step"]
        print(table(one, ["load"] + [f"cpu_ms_{p}" for p in passes], ["load"] + passes))
        lp = ["neighbour_list", "density_sum", "gradient_pass", "force_pass"]
        print()
        print(table(one, ["load"] + [f"list_cpu_ms_{p}" for p in lp], ["load"] + [f"list: {p}" for p in lp]))
    m = _rows("memory.csv")
    if m:
        print(f"\nmemory: {m[-1]['bytes_per_particle_peak_rss']:.0f} B/particle peak RSS slope, "
              f"state {m[-1]['state_bytes_per_particle']:.0f} B/particle")
    c = _rows("compile.csv")
    if c:
        print("\n" + table(c, ["cache", "import_s", "setup_s", "first_step_s", "time_to_first_step_s"]))
    x = _rows("box.csv")
    if x:
        print("\n## box\n")
        print(table(x, ["n", "threads", "variant", "load", "cpu_ms_tree", "cpu_ms_density", "cpu_ms_gradient",
                        "cpu_ms_stress", "cpu_ms_force", "cpu_ms_total", "cpu_particle_steps_per_s",
                        "wall_ms_total", "wall_particle_steps_per_s"],
                    ["N", "threads", "variant", "load", "tree/list ms", "density ms", "gradient ms", "stress ms",
                     "force ms", "total ms (CPU)", "particle-steps/s (CPU)", "total ms (wall)",
                     "particle-steps/s (wall)"]))
    g = _rows("ring_error.csv")
    if g:
        print("\n## ring\n")
        print(table(g, ["n", "safety", "steps", "wall_s", "cpu_s", "l1_t300000s", "l1_t600000s",
                        "convergence_order_in_spacing", "load"],
                    ["N", "safety", "steps", "wall s", "CPU s", "L1 (3e5 s)", "L1 (6e5 s)", "order in dx", "load"]))
    d = _rows("disc_cost.csv")
    if d:
        print("\n## disc cost\n")
        print(table(d, ["n", "steps_per_orbit", "wall_s_per_step", "cpu_s_per_step", "wall_s_per_orbit",
                        "cpu_s_per_orbit", "load"],
                    ["N", "steps/orbit", "s/step (wall)", "s/step (CPU)", "s/orbit (wall)", "s/orbit (CPU)", "load"]))
        print(f"\nfit: cost per orbit ~ N^{d[0]['fit_exponent_wall']:.2f} (wall), N^{d[0]['fit_exponent_cpu']:.2f} "
              f"(CPU); steps per orbit ~ N^{d[0]['fit_exponent_steps_per_orbit']:.2f}")


if __name__ == "__main__":
    main()
