#!/usr/bin/env bash
# Proves that wmido-core builds on its own for a bare-metal target:
# Debian's Rust toolchain, -Zbuild-std=core, target
# thumbv7em-none-eabihf, once without features and once with `defmt`.
#
# wmido-core is built through tests/nostd-check, a crate outside the main
# workspace, so it gets only the features asked for here (a workspace-wide
# build would unify in whatever the host crates enable). Without features the
# check also links a bare-metal ELF whose entry point calls the solver, so
# every symbol it reaches must resolve; with `defmt` it builds the rlib only
# (a link would need a defmt global logger and linker script).
#
# Installs missing Debian packages (one `apt-get update`, only then).
# Idempotent: a second run installs nothing and rebuilds nothing.
set -euo pipefail

target=thumbv7em-none-eabihf
linker=ld.lld-22 # from lld-22; Debian's rustc has no rust-lld
packages=(rustc-web cargo-web rust-web-src lld-22)

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
check="$root/tests/nostd-check"

trap 'rc=$?; [ "$rc" -eq 0 ] || echo "nostd: FAILED: wmido-core for $target (exit $rc)" >&2' EXIT

# shellcheck source=debian-rust.sh
source "$root/.ci/debian-rust.sh"
install_missing nostd "${packages[@]}"
echo "nostd: $(/usr/bin/rustc --version), $(/usr/bin/cargo --version)"

# No crate compiled for the target (proc-macros run on the host) may have a
# `std` feature on. A crate that needs std would also fail the build below,
# since only `core` is built for the target.
for features in "" defmt; do
    tree="$(dcargo "$check" tree --target "$target" -e normal,no-proc-macro --prefix none \
        -f '{p} [{f}]' ${features:+--features "$features"})"
    if grep -E '[[,]std[],]' <<<"$tree"; then
        echo "nostd: a target dependency enables std (features: ${features:-none})" >&2
        exit 1
    fi
done

build=(build --release -Zbuild-std=core --target "$target" --target-dir target
    --config "target.$target.linker=\"$linker\"")
dcargo "$check" "${build[@]}" --lib --bins
dcargo "$check" "${build[@]}" --lib --features defmt

echo "nostd: wmido-core builds for $target (no features, defmt)"
