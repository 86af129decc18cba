#!/usr/bin/env bash
# What the project's requirements on the DEM contact pass cost (issue 24): benchmark builds
# of the current commit with one of them switched off (the patches of benches/requirements/),
# then instruction and cache-miss counts (benches/dem_instructions.sh) and times beside
# LIGGGHTS (benches/dem_settled.sh with LIGGGHTS=1) on the settled pile of 8,000 spheres,
# one thread. The builds are for measuring only: each changes what the project guarantees.
#
#   no_ledger           the energy ledger off: `book`, `book_body` and `book_ended` return at
#                       once, the stored energy is not summed (the state is unchanged: the
#                       ledger only watches)
#   half_step_dashpots  the dashpots, the friction decay and the rolling resistance of the
#                       sphere pairs driven by the half-step velocity, as LAMMPS does, instead
#                       of the predicted end-of-step one (docs/dem-model.md section 7)
#   straight_sums       each pair's force added straight to both spheres' totals as the owner
#                       evaluates it (one thread only: the sums follow the order the pairs are
#                       met in, so they depend on the thread count and the storage order)
#   all                 the three together
#
# Usage: benches/dem_requirements.sh
# Environment: ROUNDS (timing rounds, default 5), OUT (work folder, default
# /tmp/dem_requirements; the pile is kept in /tmp/dem_settled). Runtime: five builds of
# about a minute each, about a minute of counting per build, and ROUNDS x 12 s of timing.
# The patches are made against commit 3ff599a's pass; a later change of dem/pass.rs or
# dem/step.rs may need them made again.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
OUT="${OUT:-/tmp/dem_requirements}"
mkdir -p "$OUT/bin"
tree="$OUT/tree"
if [ ! -d "$tree" ]; then
    git -C "$root" worktree add --detach "$tree" HEAD > /dev/null
fi
git -C "$tree" checkout -q --detach "$(git -C "$root" rev-parse HEAD)"

build() { # name, patches...
    local name="$1"
    shift
    git -C "$tree" checkout -q -- crates
    for p in "$@"; do
        git -C "$tree" apply "$here/requirements/$p.patch"
    done
    CARGO_TARGET_DIR="$OUT/target" cargo build --release -q -p brisance-cli \
        --manifest-path "$tree/Cargo.toml"
    cp "$OUT/target/release/brisance" "$OUT/bin/$name"
}

build base
build no_ledger no_ledger
build half_step_dashpots half_step_dashpots
build straight_sums straight_sums
build all no_ledger half_step_dashpots straight_sums
git -C "$tree" checkout -q -- crates

bins=("$OUT/bin/base" "$OUT/bin/no_ledger" "$OUT/bin/half_step_dashpots" \
    "$OUT/bin/straight_sums" "$OUT/bin/all")
ROUNDS=1 "$here/dem_settled.sh" "${bins[0]}" > /dev/null # the settled pile, if not there yet
"$here/dem_instructions.sh" "${bins[@]}"
LIGGGHTS=1 ROUNDS="${ROUNDS:-5}" "$here/dem_settled.sh" "${bins[@]}"
