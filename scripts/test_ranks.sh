#!/usr/bin/env bash
# The same numbers on any rank count (docs/parallel.md): the MPI build under `mpirun` at 1 to
# 4 ranks against the build without MPI, byte for byte. Installs Open MPI from Debian where it
# is missing, builds `--features mpi` into target/mpi, and runs the ignored tests of
# crates/brisance-cli/tests/cli_ranks.rs with that binary.
set -euo pipefail
cd "$(dirname "$0")/.."
packages="libopenmpi-dev openmpi-bin libclang-dev"
if ! dpkg -s $packages >/dev/null 2>&1; then
    sudo=""
    [ "$(id -u)" -eq 0 ] || sudo="sudo"
    $sudo apt-get update -qq
    $sudo apt-get install -y -qq $packages
fi
cargo build --release -p brisance-cli --features mpi --target-dir target/mpi
BRISANCE_MPI_BIN="$PWD/target/mpi/release/brisance" \
    cargo test --release -p brisance-cli --test cli_ranks -- --ignored --test-threads 1
