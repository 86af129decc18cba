#!/usr/bin/env python3
"""Strong and weak scaling of runs on MPI ranks, projected from what this machine measured
(docs/parallel.md, "Scaling beyond this machine").

Inputs, from `benches/ranks.sh`'s folder (OUT, default /tmp/brisance-ranks):
  ab_1t/summary.json   the air blast on one process of one thread: the time per step of the
                       gas's stages and of the shells, and the particles stepped
  ab_2r/comm_stats.json, ab_2r/summary.json
                       the same on 2 ranks: what a rank sent per step, by phase

The model, per gas step and rank, on a network of latency ALPHA and bandwidth BETA:
  compute   the gas's time over the ranks' share of the particles (the measured rate per
            thread), plus the shells' whole time (replicated on every rank) or a rank's
            share of it (partitioned, as the code does: with each sub-step's gather of
            the node sums within a rank's share and the forces of the elements at its
            edges, and each history row's gather of the element states);
  exchange  each all-to-all as (P - 1) latencies (the code's all-to-all reaches every rank)
            or 26 (neighbours only), plus the bytes a rank receives over BETA; each
            all-gather as 2 log2(P) latencies plus the bytes a rank receives (every other
            rank's part) over BETA. A collective of the code is two MPI calls (the sizes,
            then the data).
  migration and halo bytes scale with a block's faces against other blocks: one cut across
  the domain at 2 ranks, six faces of a cube of 1/P of it at P (the domain taken as a cube);
  the hits on the plate are the whole run's, gathered by every rank whatever P.

The soil (optional inputs, written by `benches/ranks.sh` when PACKING names the coarse DOB 50
wet box: bur_1t/summary.json on one process of one thread, bur_2r/comm_stats.json on 2
ranks), per DEM sub-step and rank, for spheres of half the diameter (the paper's sand):
  compute   the DEM's time per sphere sub-step over the rank's share of the spheres, and
            half as much for each ghost (a ghost evaluates only its pairs with own spheres);
            the ghosts a fraction of the own spheres measured at 2 ranks (one cut, from the
            bytes of their refresh), at P six faces of a cube of 1/P of the domain (the
            fraction grows as P^(1/3));
  exchange  the ghosts' refresh (an all-to-all of 120 bytes a ghost), the stale flag and the
            mesh's forces (two all-gathers); the builds of the lists and the gas's spheres near
            another block, once a gas step, are left out.
"""
import json
import math
import os
import sys

OUT = os.environ.get("OUT", "/tmp/brisance-ranks")
ALPHA = float(os.environ.get("ALPHA", 2e-6))    # s, one message's latency
BETA = float(os.environ.get("BETA", 10e9))      # bytes/s
GAS_STAGES = ("detonate", "drift+walls", "cell sort", "collisions")


def load(path):
    with open(os.path.join(OUT, path)) as f:
        return json.load(f)


def per_step(summary):
    """(gas s/step, shell s/step, particle-steps per step) of a one-process run."""
    t = summary["timing_s"]
    steps = summary["steps"]
    gas = sum(t.get(s, 0.0) for s in GAS_STAGES) / steps
    shell = t.get("shells", 0.0) / steps
    return gas, shell, summary["particle_steps"] / steps


def measured_exchange(stats):
    """Per phase: (bytes a rank sent per step, collectives per step), the mean over ranks."""
    ranks = stats["per_rank"]
    phases = {}
    for r in ranks:
        for name, p in r["phases"].items():
            b, c = phases.get(name, (0.0, 0.0))
            phases[name] = (b + p["bytes_sent_per_step"] / len(ranks),
                            c + p["collectives_per_step"] / len(ranks))
    return phases


def allgather(p, received):
    return 2 * math.ceil(math.log2(p)) * ALPHA + received / BETA


def alltoall(p, received, neighbours):
    k = min(p - 1, 26) if neighbours else p - 1
    return 2 * k * ALPHA + received / BETA


def step_time(p, n, base, phases, p0, shells, neighbours):
    """The time of a gas step on `p` ranks for `n` particles, from the 2-rank measurement."""
    gas, shell, n_base = base
    compute = gas * n / n_base / p
    if shells == "replicated":
        compute += shell
    elif p > 1:
        # each rank a share of the elements (a band of rows of the 75 x 75 plate), then, once
        # a shell sub-step, every rank's sums of the nodes all of whose elements are its own
        # (6 x 8 bytes) and the forces of its elements next to another rank's (4 nodes x 6 x
        # 8 bytes: the two rows at each edge of its band), never more than every element's
        substeps = phases.get("shell forces", (0.0, 1.1))[1]
        sent = min(5625 * 192, 5776 * 48 + p * 2 * 75 * 192)
        compute += shell / p + substeps * allgather(p, sent * (p - 1) / p)
        # and the element states (480 bytes an element) gathered for each history row
        rows = phases.get("shell elements", (0.0, 0.0))[1]
        compute += rows * allgather(p, 5625 * 480 * (p - 1) / p)
    else:
        compute += shell
    if p == 1:
        return compute
    # a rank's block faces against other blocks: at p0 = 2 one cut across the domain, of
    # about (the domain's volume)^(2/3); at p, six faces of a cube of 1/p of it
    surface = 6 * ((n / p) / n_base) ** (2 / 3) if p > 2 else 1.0
    t = compute
    for name, (sent, coll) in phases.items():
        # (the shells' exchanges are modelled with their compute above)
        if name in ("output", "shell forces", "shell elements"):
            continue
        if name in ("migration", "halo"):
            # what a rank sends it also receives, about
            t += coll * alltoall(p, sent * surface, neighbours)
        elif name == "drift sums and hits":
            # the hits of the whole run reach every rank
            whole = sent * p0
            t += coll * allgather(p, whole * (p - 1) / p)
        else:
            t += coll * allgather(p, sent * (p - 1))
    return t


def main():
    one = load("ab_1t/summary.json")
    base = per_step(one)
    two = load("ab_2r/comm_stats.json")
    phases = measured_exchange(two)
    p0 = two["ranks"]
    gas, shell, n = base
    print(f"measured, one process of one thread: gas {gas * 1e3:.2f} ms/step for {n:.0f} particles,"
          f" shells {shell * 1e3:.2f} ms/step")
    print("measured on 2 ranks, bytes a rank sent per step (collectives per step):")
    for name, (b, c) in phases.items():
        print(f"  {name:22} {b:12.0f} ({c:.2f})")
    print(f"network: latency {ALPHA * 1e6:.1f} us, bandwidth {BETA / 1e9:.0f} GB/s")
    # strong scaling: the seed's finest air blast, 200k/1.7M in the whole plate (the quarter
    # model's 50k/425k: twice the particles of resolution 2)
    n_fine = 2 * n
    for shells in ("replicated", "partitioned"):
        for neighbours in (False, True):
            label = f"shells {shells}, {'neighbour' if neighbours else 'all-to-all'} exchange"
            t1 = step_time(1, n_fine, base, phases, p0, shells, neighbours)
            row = []
            for p in (8, 64, 512):
                tp = step_time(p, n_fine, base, phases, p0, shells, neighbours)
                row.append(f"{p}: {t1 / (p * tp):5.1%}")
            print(f"strong, air blast 200k/1.7M, {label}: " + ", ".join(row))
    # weak scaling: free air, the particles of one rank of this run on every rank, no plate
    free = {k: v for k, v in phases.items() if k != "drift sums and hits"}
    free["drift sums and hits"] = (16.0 * 1, phases.get("drift sums and hits", (0, 1))[1])
    gas_only = (gas, 0.0, n)
    share = n / p0
    for neighbours in (False, True):
        t1 = step_time(1, share, gas_only, free, p0, "replicated", neighbours)
        row = []
        for p in (8, 64, 512):
            tp = step_time(p, share * p, gas_only, free, p0, "replicated", neighbours)
            row.append(f"{p}: {t1 / tp:5.1%}")
        label = "neighbour" if neighbours else "all-to-all"
        print(f"weak, free air {share:.0f} particles a rank, {label} exchange: " + ", ".join(row))
    soil_projection()


def soil_projection():
    """Strong scaling of the DEM stage of a buried case from the coarse DOB 50 wet runs, at the
    paper's resolution (spheres of half the diameter: 8 times the 11 mm box's, in the same
    quarter model)."""
    try:
        one = load("bur_1t/summary.json")
        two = load("bur_2r/comm_stats.json")
    except FileNotFoundError:
        print("soil: no buried runs in OUT (run benches/ranks.sh with PACKING set)")
        return
    dem = one["dem"]
    t_sphere = one["timing_s"]["dem"] / dem["sphere_steps"]
    substeps, spheres = dem["substeps"], dem["spheres"]
    ranks = two["per_rank"]
    # what a rank sent in the DEM's sub-steps: most of it the ghosts' refresh, 120 bytes a
    # ghost and sub-step
    sub = sum(r["phases"]["soil sub-steps"]["bytes_sent"] for r in ranks) / len(ranks)
    ghosts2 = sub / substeps / 120 / (spheres / len(ranks))
    print(f"soil, measured: {t_sphere * 1e6:.2f} us a sphere sub-step on one thread, "
          f"{spheres} spheres, {substeps} sub-steps; on 2 ranks {sub / substeps:.0f} bytes a "
          f"rank and sub-step, ghosts about {ghosts2:.2f} of a rank's own spheres")
    scale = 8
    n = spheres * scale
    # the ghost layer is a fixed number of sphere diameters: at half the diameter it is half
    # as thick against the box
    f2 = ghosts2 / scale ** (1 / 3)

    def sub_step(p, neighbours):
        if p == 1:
            return t_sphere * n
        f = f2 if p == 2 else 3 * f2 * p ** (1 / 3)
        own = n / p
        t = t_sphere * own * (1 + 0.5 * f)
        # the ghosts' refresh, then the stale flag and the mesh's forces
        t += alltoall(p, 120 * own * f, neighbours) + 2 * allgather(p, 64 * (p - 1))
        return t

    for neighbours in (False, True):
        row = [f"{p}: {sub_step(1, neighbours) / (p * sub_step(p, neighbours)):5.1%}"
               for p in (8, 64, 512)]
        label = "neighbour" if neighbours else "all-to-all"
        print(f"strong, the DEM of a buried case at the paper's resolution ({n} spheres, the "
              f"quarter model), "
              f"{label} exchange: " + ", ".join(row))


if __name__ == "__main__":
    sys.exit(main())
