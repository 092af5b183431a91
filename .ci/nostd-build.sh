#!/usr/bin/env bash
# Proves that wmido-core builds on its own for a bare-metal target
# (design.md §8): Debian's Rust toolchain, -Zbuild-std=core, target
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

missing=()
for pkg in "${packages[@]}"; do
    if [ "$(dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null)" != "install ok installed" ]; then
        missing+=("$pkg")
    fi
done
if [ "${#missing[@]}" -gt 0 ]; then
    sudo=()
    [ "$(id -u)" -eq 0 ] || sudo=(sudo)
    echo "nostd: installing ${missing[*]}"
    "${sudo[@]}" apt-get update -qq
    "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive \
        apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# Debian's cargo and rustc only (the rustup toolchain has no thumb targets);
# no inherited flags, wrappers or target dir that would change the build.
dcargo() {
    (cd "$check" && env \
        -u RUSTFLAGS -u CARGO_ENCODED_RUSTFLAGS -u CARGO_BUILD_RUSTFLAGS \
        -u RUSTC_WRAPPER -u CARGO_BUILD_RUSTC_WRAPPER -u CARGO_TARGET_DIR \
        -u CARGO_BUILD_TARGET -u RUSTUP_TOOLCHAIN \
        PATH=/usr/bin:/bin RUSTC=/usr/bin/rustc RUSTC_BOOTSTRAP=1 \
        /usr/bin/cargo "$@")
}
echo "nostd: $(/usr/bin/rustc --version), $(/usr/bin/cargo --version)"

# No crate compiled for the target (proc-macros run on the host) may have a
# `std` feature on. A crate that needs std would also fail the build below,
# since only `core` is built for the target.
for features in "" defmt; do
    tree="$(dcargo tree --target "$target" -e normal,no-proc-macro --prefix none \
        -f '{p} [{f}]' ${features:+--features "$features"})"
    if grep -E '[[,]std[],]' <<<"$tree"; then
        echo "nostd: a target dependency enables std (features: ${features:-none})" >&2
        exit 1
    fi
done

build=(build --release -Zbuild-std=core --target "$target" --target-dir target
    --config "target.$target.linker=\"$linker\"")
dcargo "${build[@]}" --lib --bins
dcargo "${build[@]}" --lib --features defmt

echo "nostd: wmido-core builds for $target (no features, defmt)"
